#include "render/gl/sun_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/LU>

namespace occ::gl {

SunCamera fit_sun_camera(const Eigen::Vector3f& sun_dir, const Eigen::AlignedBox3f& bounds,
                         int map_size) {
  // Light frame: looks along -sun_dir; any up not parallel to it.
  const Eigen::Vector3f forward = -sun_dir.normalized();
  const Eigen::Vector3f helper =
      std::abs(forward.z()) < 0.99f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX();
  const Eigen::Vector3f right = forward.cross(helper).normalized();
  const Eigen::Vector3f up = right.cross(forward);
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  view.block<1, 3>(0, 0) = right.transpose();
  view.block<1, 3>(1, 0) = up.transpose();
  view.block<1, 3>(2, 0) = -forward.transpose();
  const Eigen::Vector3f centre = bounds.center();
  view.block<3, 1>(0, 3) = -(view.block<3, 3>(0, 0) * centre);

  // Tight box around the 8 corners in light space (camera looks down -z).
  Eigen::AlignedBox3f box;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f corner = bounds.corner(Eigen::AlignedBox3f::CornerType(c));
    box.extend((view * corner.homogeneous()).head<3>());
  }
  const float margin = 0.05f * box.diagonal().norm() + 0.1f;
  const float l = box.min().x() - margin, r = box.max().x() + margin;
  const float b = box.min().y() - margin, t = box.max().y() + margin;
  const float n = -box.max().z() - margin, f = -box.min().z() + margin;
  Eigen::Matrix4f ortho = Eigen::Matrix4f::Identity();
  ortho(0, 0) = 2.0f / (r - l);
  ortho(1, 1) = 2.0f / (t - b);
  ortho(2, 2) = -2.0f / (f - n);
  ortho(0, 3) = -(r + l) / (r - l);
  ortho(1, 3) = -(t + b) / (t - b);
  ortho(2, 3) = -(f + n) / (f - n);

  SunCamera sun;
  sun.view_projection = ortho * view;
  Eigen::Matrix4f to_unit = Eigen::Matrix4f::Identity();  // NDC [-1,1] -> [0,1]
  to_unit.block<3, 3>(0, 0) *= 0.5f;
  to_unit.block<3, 1>(0, 3).setConstant(0.5f);
  sun.shadow_matrix = to_unit * sun.view_projection;
  sun.texel_metres = std::max(r - l, t - b) / float(map_size);
  return sun;
}

namespace {

// The half-spaces -w <= x, y (, z) <= w of clip space as planes n.p + d >= 0 in world space,
// normalised so that n.p + d is a distance in metres. Without the depth planes only w >= 0 (in
// front of the eye) is kept: the ground is drawn with depth clamping, which turns off near and
// far clipping, so a perspective camera sees it right up to the eye.
struct Plane {
  Eigen::Vector3d n;
  double d;
};
void add_clip_planes(const Eigen::Matrix4f& m, bool depth_planes, std::vector<Plane>& planes) {
  const Eigen::Matrix4d md = m.cast<double>();
  auto add = [&](const Eigen::Vector4d& row) {
    const double len = row.head<3>().norm();
    if (len > 1e-12) planes.push_back({row.head<3>() / len, row.w() / len});
  };
  const Eigen::Vector4d w = md.row(3).transpose();
  for (int axis = 0; axis < (depth_planes ? 3 : 2); ++axis) {
    add(w + md.row(axis).transpose());
    add(w - md.row(axis).transpose());
  }
  if (!depth_planes) add(w);  // orthographic cameras: w = 1, no plane
}

}  // namespace

TexelRect visible_shadow_texels(const SunCamera& sun, const Eigen::Matrix4f& camera_view_projection,
                                int map_size, int margin) {
  std::vector<Plane> planes;
  add_clip_planes(camera_view_projection, /*depth_planes=*/false, planes);
  add_clip_planes(sun.view_projection, /*depth_planes=*/true, planes);
  const Eigen::Matrix4d light = sun.view_projection.cast<double>();
  constexpr double kInside = 1e-4;  // metres
  double lo_x = std::numeric_limits<double>::infinity(), hi_x = -lo_x, lo_y = lo_x, hi_y = hi_x;
  const size_t n = planes.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t k = j + 1; k < n; ++k) {
        Eigen::Matrix3d a;
        a << planes[i].n.transpose(), planes[j].n.transpose(), planes[k].n.transpose();
        if (std::abs(a.determinant()) < 1e-9) continue;  // parallel planes: no single point
        const Eigen::Vector3d p =
            a.partialPivLu().solve(Eigen::Vector3d(-planes[i].d, -planes[j].d, -planes[k].d));
        bool inside = true;
        for (const Plane& q : planes) inside = inside && q.n.dot(p) + q.d >= -kInside;
        if (!inside) continue;
        const Eigen::Vector4d c = light * p.homogeneous();  // orthographic: w = 1
        lo_x = std::min(lo_x, c.x());
        hi_x = std::max(hi_x, c.x());
        lo_y = std::min(lo_y, c.y());
        hi_y = std::max(hi_y, c.y());
      }
  TexelRect rect;
  if (!(lo_x <= hi_x && lo_y <= hi_y)) return rect;  // no vertex: nothing visible is in the map
  auto texel = [&](double ndc) { return 0.5 * (ndc + 1.0) * map_size; };
  rect.x0 = std::clamp(int(std::floor(texel(lo_x))) - margin, 0, map_size);
  rect.x1 = std::clamp(int(std::ceil(texel(hi_x))) + margin, 0, map_size);
  rect.y0 = std::clamp(int(std::floor(texel(lo_y))) - margin, 0, map_size);
  rect.y1 = std::clamp(int(std::ceil(texel(hi_y))) + margin, 0, map_size);
  return rect;
}

}  // namespace occ::gl
