// The orthographic camera of the sun's shadow map, fitted tightly around the scene's bounds so
// the map's texels are spent on what can cast or receive shadows.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace occ::gl {

struct SunCamera {
  Eigen::Matrix4f view_projection;  // world -> light clip space (OpenGL NDC)
  Eigen::Matrix4f shadow_matrix;    // world -> [0,1]^3 shadow-map coordinates and depth
  float texel_metres = 0;           // one shadow-map texel, in metres
};

// `sun_dir` points towards the sun (unit); `bounds` must not be empty.
SunCamera fit_sun_camera(const Eigen::Vector3f& sun_dir, const Eigen::AlignedBox3f& bounds,
                         int map_size);

// A rectangle of shadow-map texels, [x0, x1) x [y0, y1) in GL window coordinates (bottom-up).
struct TexelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  int64_t area() const { return empty() ? 0 : int64_t(x1 - x0) * (y1 - y0); }
};

// The texels of the map that a camera can look up: its view volume (the side planes and the eye
// plane; no near or far plane, the ground is drawn with depth clamping) clipped to the light's box
// and projected into the map, grown by `margin` texels for the filter's footprint. Exact for a
// convex polytope: its vertices are where three of its (at most eleven) planes meet. Drawing the
// shadow pass only there (a scissor) gives the same look-ups for a fraction of the rasterising when
// the camera sees part of the scene, as a chase camera does. Empty when the camera sees nothing the
// map covers.
TexelRect visible_shadow_texels(const SunCamera& sun, const Eigen::Matrix4f& camera_view_projection,
                                int map_size, int margin);

}  // namespace occ::gl
