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
  const double vs = spec.voxel_size;
  const Eigen::Vector3d g = (origin - spec.origin.cast<double>()) / vs;  // voxel units
  int idx[3] = {int(std::floor(g.x())), int(std::floor(g.y())), int(std::floor(g.z()))};
  const int dims[3] = {spec.nx, spec.ny, spec.nz};
  for (int a = 0; a < 3; ++a)
    if (idx[a] < 0 || idx[a] >= dims[a]) return;
  int step[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double d = dir[a];
    if (d > 0) {
      step[a] = 1;
      t_delta[a] = 1.0 / d;
      t_max[a] = (idx[a] + 1 - g[a]) / d;
    } else if (d < 0) {
      step[a] = -1;
      t_delta[a] = -1.0 / d;
      t_max[a] = (g[a] - idx[a]) / -d;
    } else {
      step[a] = 0;
      t_delta[a] = t_max[a] = 1e30;
    }
  }
  const double t_end = max_range / vs;
  const size_t sx = size_t(spec.ny) * size_t(spec.nz), sy = size_t(spec.nz);
  const std::ptrdiff_t stride[3] = {std::ptrdiff_t(sx), std::ptrdiff_t(sy), 1};
  size_t lin = size_t(idx[0]) * sx + size_t(idx[1]) * sy + size_t(idx[2]);
  for (;;) {
    mask[lin] = 1;
    if (sem[lin] != kFree) return;
    const int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[a] > t_end) return;
    idx[a] += step[a];
    if (idx[a] < 0 || idx[a] >= dims[a]) return;
    lin = size_t(std::ptrdiff_t(lin) + step[a] * stride[a]);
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
    for (int a = 0; a < opt.azimuth_steps; ++a) {
      const double az = 2 * 3.14159265358979323846 * a / opt.azimuth_steps;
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
      for (int iu = 0; iu <= nu; ++iu) {
        const double u = -tu + 2 * tu * iu / nu;
        // Camera looking along +x with y left and z up, then turned by the camera's yaw.
        const Eigen::Vector3d d = Eigen::Vector3d(1.0, u, v).normalized();
        const Eigen::Vector3d dir(cy * d.x() - sy * d.y(), sy * d.x() + cy * d.y(), d.z());
        cast_ray(spec, grid.semantics.data(), mask.data(), cam.position, dir, opt.max_range);
      }
    }
  }
}

}  // namespace occ::gen
