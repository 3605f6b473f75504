// The orthographic camera of the sun's shadow map, fitted tightly around the scene's bounds so
// the map's texels are spent on what can cast or receive shadows.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace occ::gl {

struct SunCamera {
  Eigen::Matrix4f view_projection;  // world -> light clip space (OpenGL NDC)
  Eigen::Matrix4f shadow_matrix;    // world -> [0,1]^3 shadow-map coordinates and depth
  float texel_metres = 0;           // one shadow-map texel, in metres
};

// `sun_dir` points towards the sun (unit); `bounds` must not be empty.
SunCamera fit_sun_camera(const Eigen::Vector3f& sun_dir, const Eigen::AlignedBox3f& bounds,
                         int map_size);

}  // namespace occ::gl
