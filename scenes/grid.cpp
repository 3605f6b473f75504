#include "scenes/grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "scenes/error.h"

namespace occ {

std::optional<Eigen::Vector3i> GridSpec::locate(const Eigen::Vector3f& p) const {
  Eigen::Vector3f rel = (p - origin) / voxel_size;
  int i = int(std::floor(rel.x())), j = int(std::floor(rel.y())), k = int(std::floor(rel.z()));
  if (!contains(i, j, k)) return std::nullopt;
  return Eigen::Vector3i(i, j, k);
}

OccupancyGrid OccupancyGrid::empty(const GridSpec& spec) {
  OccupancyGrid g;
  g.spec = spec;
  g.semantics.assign(spec.count(), kFree);
  return g;
}

ClassHistogram OccupancyGrid::histogram() const {
  // Four interleaved counters per value: consecutive equal voxels (most of a grid) would
  // otherwise serialise on one counter's store-to-load chain.
  std::array<std::array<uint32_t, 256>, 4> counts{};
  const size_t n = semantics.size();
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    ++counts[0][semantics[i]];
    ++counts[1][semantics[i + 1]];
    ++counts[2][semantics[i + 2]];
    ++counts[3][semantics[i + 3]];
  }
  for (; i < n; ++i) ++counts[0][semantics[i]];
  ClassHistogram h{};
  for (int v = 0; v < kNumClasses; ++v)
    h[size_t(v)] = uint64_t(counts[0][v]) + counts[1][v] + counts[2][v] + counts[3][v];
  return h;
}

size_t OccupancyGrid::occupied_count() const {
  size_t n = 0;
  for (uint8_t v : semantics) n += v != kFree;
  return n;
}

void OccupancyGrid::validate(const std::string& where) const {
  if (spec.nx <= 0 || spec.ny <= 0 || spec.nz <= 0 || !(spec.voxel_size > 0))
    throw Error(where, "invalid grid dimensions");
  if (semantics.size() != spec.count())
    throw Error(where, "semantics has " + std::to_string(semantics.size()) +
                           " voxels, grid needs " + std::to_string(spec.count()));
  if (!mask_lidar.empty() && mask_lidar.size() != spec.count())
    throw Error(where, "mask_lidar size does not match the grid");
  if (!mask_camera.empty() && mask_camera.size() != spec.count())
    throw Error(where, "mask_camera size does not match the grid");
  // A vectorisable max over the labels first (a per-voxel early exit does not vectorise and
  // cost ~0.6 ms a frame); the bad voxel is located only when there is one.
  uint8_t top = 0;
  for (uint8_t v : semantics) top = std::max(top, v);
  if (top < kNumClasses) return;
  for (size_t n = 0; n < semantics.size(); ++n)
    if (semantics[n] >= kNumClasses)
      throw Error(where, "label " + std::to_string(int(semantics[n])) + " > 17 at flat index " +
                             std::to_string(n));
}

}  // namespace occ
