// The shadow map's light camera: everything in the bounds lands inside the map, nearer the sun
// means smaller depth, and the map's texels are spent on the bounds (a tight fit).
#include <gtest/gtest.h>

#include <cmath>

#include "render/gl/sun_camera.h"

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
        for (int a = 0; a < 3; ++a) {
          EXPECT_GT(s[a], 0.0f) << elevation << " " << azimuth;
          EXPECT_LT(s[a], 1.0f) << elevation << " " << azimuth;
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

}  // namespace
}  // namespace occ::gl
