#include "render/gl/sun_camera.h"

#include <cmath>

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

}  // namespace occ::gl
