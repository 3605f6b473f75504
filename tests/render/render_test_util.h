// Helpers shared by the renderer tests: small synthetic grids and the real Occ3D sample.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "render/render_scene.h"
#include "scenes/error.h"
#include "scenes/grid.h"
#include "scenes/occ3d_io.h"

namespace occ::test {

inline std::filesystem::path sample_labels() {
  return std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
}

// Where tests drop the images they render, for people to look at.
inline std::filesystem::path output_dir() {
  auto p = std::filesystem::path(OCC_BINARY_DIR) / "test-output/render";
  std::filesystem::create_directories(p);
  return p;
}

// A road (driveable surface, k = 0..1) with a few buildings, cars and trees: deterministic and
// small enough for fast golden images.
inline OccupancyGrid synthetic_street() {
  OccupancyGrid g = OccupancyGrid::empty();
  const GridSpec& s = g.spec;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const bool road = std::abs(j - 100) < 12;
      const bool walk = !road && std::abs(j - 100) < 17;
      for (int k = 0; k <= 1; ++k) g.at(i, j, k) = road ? 11 : walk ? 13 : 14;
      if (walk) g.at(i, j, 2) = 13;
    }
  auto box = [&](int i0, int i1, int j0, int j1, int k0, int k1, uint8_t c) {
    for (int i = i0; i < i1; ++i)
      for (int j = j0; j < j1; ++j)
        for (int k = k0; k < k1; ++k)
          if (s.contains(i, j, k)) g.at(i, j, k) = c;
  };
  box(60, 90, 125, 150, 2, 14, 15);  // building, left
  box(110, 150, 50, 78, 2, 12, 15);  // building, right
  box(112, 123, 104, 109, 2, 6, 4);  // car ahead, left lane
  box(70, 81, 91, 96, 2, 6, 4);      // car behind, right lane
  box(130, 160, 92, 98, 2, 10, 10);  // truck ahead
  box(95, 98, 120, 123, 2, 7, 7);    // pedestrian on the sidewalk
  for (int t = 0; t < 6; ++t) box(40 + 25 * t, 44 + 25 * t, 80, 84, 2, 13, 16);  // trees
  box(100, 102, 84, 86, 2, 4, 1);                                                // barrier
  return g;
}

}  // namespace occ::test
