#include "scenes/gen/sensors.h"

#include <algorithm>
#include <cmath>

namespace occ::gen {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Marks voxels along one ray from `origin` (metres, ego frame) in unit direction `dir` until the
// first occupied voxel (marked too), the grid boundary or `max_range`.
void cast_ray(const GridSpec& spec, const uint8_t* sem, uint8_t* mask, const Eigen::Vector3d& origin,
              const Eigen::Vector3d& dir, double max_range) {
  const float vs = spec.voxel_size;
  const Eigen::Vector3f g = (origin.cast<float>() - spec.origin) / vs;  // voxel units
  int idx[3] = {int(std::floor(g.x())), int(std::floor(g.y())), int(std::floor(g.z()))};
  const int dims[3] = {spec.nx, spec.ny, spec.nz};
  for (int a = 0; a < 3; ++a)
    if (idx[a] < 0 || idx[a] >= dims[a]) return;
  const std::ptrdiff_t stride[3] = {std::ptrdiff_t(spec.ny) * spec.nz, spec.nz, 1};
  // Per axis: how far (in voxels along the ray) to the next boundary, per-voxel increment, the
  // linear-index step and the number of boundaries left before the ray leaves the grid.
  float t_max[3], t_delta[3];
  std::ptrdiff_t dlin[3];
  int left[3];
  for (int a = 0; a < 3; ++a) {
    const float d = float(dir[a]);
    if (d > 1e-9f) {
      t_delta[a] = 1.0f / d;
      t_max[a] = (float(idx[a] + 1) - g[a]) / d;
      dlin[a] = stride[a];
      left[a] = dims[a] - 1 - idx[a];
    } else if (d < -1e-9f) {
      t_delta[a] = -1.0f / d;
      t_max[a] = (g[a] - float(idx[a])) / -d;
      dlin[a] = -stride[a];
      left[a] = idx[a];
    } else {
      t_delta[a] = t_max[a] = 1e30f;
      dlin[a] = 0;
      left[a] = 1 << 30;
    }
  }
  const float t_end = float(max_range) / vs;
  std::ptrdiff_t lin = idx[0] * stride[0] + idx[1] * stride[1] + idx[2];
  for (;;) {
    mask[lin] = 1;
    if (sem[lin] != kFree) return;
    const int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[a] > t_end || left[a]-- == 0) return;
    lin += dlin[a];
    t_max[a] += t_delta[a];
  }
}

}  // namespace

std::array<CameraSpec, 6> default_camera_rig() {
  // Positions above the ground as on the nuScenes car; z in the ego frame (ground at -0.8).
  return {{
      {"CAM_FRONT", 0.0, 64.6, 39.1, {1.70, 0.00, 0.72}},
      {"CAM_FRONT_LEFT", 55.0, 64.6, 39.1, {1.52, 0.49, 0.72}},
      {"CAM_FRONT_RIGHT", -55.0, 64.6, 39.1, {1.52, -0.49, 0.72}},
      {"CAM_BACK_LEFT", 110.0, 64.6, 39.1, {1.04, 0.48, 0.76}},
      {"CAM_BACK_RIGHT", -110.0, 64.6, 39.1, {1.04, -0.48, 0.76}},
      {"CAM_BACK", 180.0, 89.4, 58.2, {0.03, 0.00, 0.77}},
  }};
}

void lidar_mask(const OccupancyGrid& grid, std::vector<uint8_t>& mask, const LidarOptions& opt) {
  const GridSpec& spec = grid.spec;
  mask.assign(spec.count(), 0);
  for (int b = 0; b < opt.beams; ++b) {
    const double el = (opt.min_elevation_deg +
                       (opt.max_elevation_deg - opt.min_elevation_deg) * b / std::max(1, opt.beams - 1)) * kDeg;
    const double ce = std::cos(el), se = std::sin(el);
    int steps = opt.azimuth_steps;
    if (el < -0.02) {
      const double ground_range = (opt.position.z() - opt.ground_z) / std::tan(-el);
      const int needed = int(std::ceil(2 * 3.14159265358979323846 * ground_range / opt.ground_spacing));
      steps = std::clamp(needed, std::min(360, opt.azimuth_steps), opt.azimuth_steps);
    }
    for (int a = 0; a < steps; ++a) {
      const double az = 2 * 3.14159265358979323846 * a / steps;
      cast_ray(spec, grid.semantics.data(), mask.data(), opt.position,
               Eigen::Vector3d(ce * std::cos(az), ce * std::sin(az), se), opt.max_range);
    }
  }
}

void camera_mask(const OccupancyGrid& grid, std::vector<uint8_t>& mask, const CameraOptions& opt,
                 const std::array<CameraSpec, 6>& rig) {
  const GridSpec& spec = grid.spec;
  mask.assign(spec.count(), 0);
  const double step = std::tan(opt.angular_step_deg * kDeg);
  for (const CameraSpec& cam : rig) {
    // Rays through a regular grid on the image plane (pinhole), so the whole frustum is covered.
    const double tu = std::tan(cam.hfov_deg * kDeg / 2), tv = std::tan(cam.vfov_deg * kDeg / 2);
    const int nu = int(std::ceil(2 * tu / step)), nv = int(std::ceil(2 * tv / step));
    const double cy = std::cos(cam.yaw_deg * kDeg), sy = std::sin(cam.yaw_deg * kDeg);
    for (int iv = 0; iv <= nv; ++iv) {
      const double v = -tv + 2 * tv * iv / nv;
      int nu_row = nu;
      if (v < -0.02) {
        const double ground_range = (cam.position.z() - opt.ground_z) / -v;  // along the optical axis
        const double du = std::clamp(opt.ground_spacing / ground_range, step, 4 * step);
        nu_row = std::max(1, int(std::ceil(2 * tu / du)));
      }
      for (int iu = 0; iu <= nu_row; ++iu) {
        const double u = -tu + 2 * tu * iu / nu_row;
        // Camera looking along +x with y left and z up, then turned by the camera's yaw.
        const Eigen::Vector3d d = Eigen::Vector3d(1.0, u, v).normalized();
        const Eigen::Vector3d dir(cy * d.x() - sy * d.y(), sy * d.x() + cy * d.y(), d.z());
        cast_ray(spec, grid.semantics.data(), mask.data(), cam.position, dir, opt.max_range);
      }
    }
  }
}

}  // namespace occ::gen
