// The shadow map's light camera: everything in the bounds lands inside the map, nearer the sun
// means smaller depth, and the map's texels are spent on the bounds (a tight fit).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "render/camera.h"
#include "render/gl/sun_camera.h"
#include "scenes/grid.h"

namespace occ::gl {
namespace {

Eigen::Vector3f to_map(const SunCamera& sun, const Eigen::Vector3f& p) {
  const Eigen::Vector4f s = sun.shadow_matrix * p.homogeneous();
  return s.head<3>() / s.w();
}

TEST(SunCamera, BoundsFitInsideTheMapAndDepthGrowsAwayFromTheSun) {
  const Eigen::AlignedBox3f grid(Eigen::Vector3f(-40, -40, -1), Eigen::Vector3f(40, 40, 5.4f));
  for (float elevation : {10.0f, 50.0f, 89.0f, 90.0f})
    for (float azimuth : {0.0f, 135.0f, 270.0f}) {
      const float el = elevation * float(M_PI) / 180, az = azimuth * float(M_PI) / 180;
      const Eigen::Vector3f sun_dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                    std::sin(el));
      const SunCamera sun = fit_sun_camera(sun_dir.normalized(), grid, 2048);
      float lo = 1, hi = 0;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3f s = to_map(sun, grid.corner(Eigen::AlignedBox3f::CornerType(c)));
        // Casters stay clear of the map's outer texels, so its edge keeps the cleared depth 1
        // and clamping look-ups to the edge reads "lit" outside the map (gl_targets.cpp).
        const float edge = 2.0f / 2048;
        for (int a = 0; a < 3; ++a) {
          EXPECT_GT(s[a], a < 2 ? edge : 0.0f) << elevation << " " << azimuth;
          EXPECT_LT(s[a], a < 2 ? 1.0f - edge : 1.0f) << elevation << " " << azimuth;
          lo = std::min(lo, a < 2 ? s[a] : lo);
          hi = std::max(hi, a < 2 ? s[a] : hi);
        }
      }
      EXPECT_LT(lo, 0.1f);  // tight: the bounds span most of the map
      EXPECT_GT(hi, 0.9f);
      const Eigen::Vector3f centre = grid.center();
      EXPECT_LT(to_map(sun, centre + sun_dir).z(), to_map(sun, centre).z());
      EXPECT_GT(sun.texel_metres, 0.0f);
      EXPECT_LT(sun.texel_metres, 0.2f);
    }
}

// The shadow pass draws only visible_shadow_texels(): every point any pixel of the camera sees
// (anywhere along its ray, the ground beyond the far plane included) must look up inside it,
// and a chase camera, which sees the road ahead, must need clearly less than the whole map.
TEST(SunCamera, VisibleTexelsHoldEveryLookUpOfTheCamera) {
  GridSpec spec;  // Occ3D: 200 x 200 x 16 of 0.4 m
  const Eigen::AlignedBox3f bounds(spec.origin, spec.max_corner());
  constexpr int kMapSize = 1024, kMargin = 5;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (const std::string view : {"chase", "front", "orbit", "overview"})
    for (float elevation : {15.0f, 50.0f, 85.0f})
      for (float azimuth : {20.0f, 200.0f}) {
        const float el = elevation * float(M_PI) / 180, az = azimuth * float(M_PI) / 180;
        const Eigen::Vector3f sun_dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                      std::sin(el));
        const SunCamera sun = fit_sun_camera(sun_dir, bounds, kMapSize);
        const Camera camera = camera_preset(view, spec, 320, 180);
        const TexelRect rect =
            visible_shadow_texels(sun, camera.view_projection(), kMapSize, kMargin);
        const std::string where =
            view + " sun " + std::to_string(int(elevation)) + "/" + std::to_string(int(azimuth));
        ASSERT_FALSE(rect.empty()) << where;
        int inside_light_box = 0;
        for (int i = 0; i < 4000; ++i) {
          // The view's four borders as well as its interior.
          float px = unit(rng) * 320.0f, py = unit(rng) * 180.0f;
          if (i < 100)
            px = 0.0f;
          else if (i < 200)
            px = 320.0f;
          else if (i < 300)
            py = 0.0f;
          else if (i < 400)
            py = 180.0f;
          Eigen::Vector3f origin, dir;
          camera.ray(px, py, origin, dir);
          const float t = unit(rng) * 400.0f;
          const Eigen::Vector3f p = origin + t * dir;
          const Eigen::Vector3f m = to_map(sun, p);
          if (m.x() < 0 || m.x() > 1 || m.y() < 0 || m.y() > 1 || m.z() < 0 || m.z() > 1)
            continue;  // outside the light's box: the border colour, no texel looked up
          ++inside_light_box;
          const float tx = m.x() * kMapSize, ty = m.y() * kMapSize;
          // At least the margin inside the rect, except where it is clamped to the map.
          auto lo = [&](int edge) { return float(edge > 0 ? edge + kMargin : 0) - 1e-2f; };
          auto hi = [&](int edge) {
            return float(edge < kMapSize ? edge - kMargin : kMapSize) + 1e-2f;
          };
          EXPECT_GE(tx, lo(rect.x0)) << where;
          EXPECT_LE(tx, hi(rect.x1)) << where;
          EXPECT_GE(ty, lo(rect.y0)) << where;
          EXPECT_LE(ty, hi(rect.y1)) << where;
        }
        EXPECT_GT(inside_light_box, 100) << where;
        if (view == "chase") {  // 0.54-0.66 of the map here; 0.72-0.86 with the sun at 15 deg
          EXPECT_LT(double(rect.area()), (elevation < 30 ? 0.9 : 0.7) * kMapSize * kMapSize)
              << where;
        }
      }
}

TEST(SunCamera, NoVisibleTexelsWhenTheCameraLooksAwayFromTheMap) {
  GridSpec spec;
  const Eigen::AlignedBox3f bounds(spec.origin, spec.max_corner());
  const SunCamera sun =
      fit_sun_camera(Eigen::Vector3f(0.3f, 0.2f, 0.93f).normalized(), bounds, 512);
  // Far above the scene, looking up at the sky.
  const Camera camera = custom_camera({0, 0, 500}, {0, 0, 900}, {1, 0, 0}, 40.0f, 64, 64);
  EXPECT_TRUE(visible_shadow_texels(sun, camera.view_projection(), 512, 5).empty());
}

}  // namespace
}  // namespace occ::gl
