#include "scenes/gen/voxelize.h"

#include <cmath>
#include <cstring>

namespace occ::gen {

OccupancyGrid voxelise_frame(const WorldMap& map, const std::vector<ThinColumn>& columns,
                             const std::vector<SolidBox>& boxes, const EgoPose2& ego,
                             const GridSpec& spec) {
  OccupancyGrid grid = OccupancyGrid::empty(spec);
  const int nz = std::min(spec.nz, kColumnLayers);
  const double vs = spec.voxel_size;
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  const Vec2 ex(c, s), ey(-s, c);  // ego axes in the world

  // Grid layer holding a surface at global height h (layer k of a map column sits k above it).
  auto layer_of = [&](double h) {
    return int(std::floor((ego.to_ego_z(h) - spec.origin.z()) / vs));
  };

  // Step 1: static town, one map lookup per voxel column, shifted by the ground's relief.
  for (int i = 0; i < spec.nx; ++i) {
    const double x = spec.origin.x() + vs * (i + 0.5);
    const Vec2 row = ego.pos + ex * x;
    for (int j = 0; j < spec.ny; ++j) {
      const double y = spec.origin.y() + vs * (j + 0.5);
      const Vec2 p = row + ey * y;
      const uint8_t* col = map.column_at(p);
      const int shift = layer_of(map.height_at(p));
      uint8_t* out = &grid.semantics[spec.index(i, j, 0)];
      for (int k = std::max(0, -shift); k < kColumnLayers && k + shift < nz; ++k)
        out[k + shift] = col[k];
    }
  }

  auto cell_of = [&](const Vec2& ego_xy, int* i, int* j) {
    *i = int(std::floor((ego_xy.x() - spec.origin.x()) / vs));
    *j = int(std::floor((ego_xy.y() - spec.origin.y()) / vs));
    return *i >= 0 && *j >= 0 && *i < spec.nx && *j < spec.ny;
  };

  // Step 2: poles and trunks, exactly one voxel column each.
  for (const ThinColumn& tc : columns) {
    int i, j;
    if (!cell_of(ego.to_ego(tc.pos), &i, &j)) continue;
    const int shift = layer_of(map.height_at(tc.pos));
    for (int k = std::max(0, shift); k <= std::min(nz - 1, shift + last_layer(tc.z1)); ++k)
      grid.semantics[spec.index(i, j, k)] = tc.occ_class;
  }

  // Step 3: agents, every voxel whose centre lies in the box (at least the centre voxel).
  for (const SolidBox& b : boxes) {
    const Vec2 ce = ego.to_ego(b.footprint.center);
    const double r = b.footprint.bounding_radius();
    if (std::abs(ce.x()) > 40 + r || std::abs(ce.y()) > 40 + r) continue;
    const OrientedBox local{ce, b.footprint.yaw - ego.yaw, b.footprint.half_length,
                            b.footprint.half_width};
    const int shift = layer_of(b.base);
    const int k0 = std::max(0, shift), k1 = std::min(nz - 1, shift + last_layer(b.height));
    const int i0 = std::max(0, int(std::floor((ce.x() - r - spec.origin.x()) / vs)));
    const int i1 = std::min(spec.nx - 1, int(std::floor((ce.x() + r - spec.origin.x()) / vs)));
    const int j0 = std::max(0, int(std::floor((ce.y() - r - spec.origin.y()) / vs)));
    const int j1 = std::min(spec.ny - 1, int(std::floor((ce.y() + r - spec.origin.y()) / vs)));
    bool any = false;
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const Vec2 vc(spec.origin.x() + vs * (i + 0.5), spec.origin.y() + vs * (j + 0.5));
        if (!local.contains(vc)) continue;
        any = true;
        for (int k = k0; k <= k1; ++k) grid.semantics[spec.index(i, j, k)] = b.occ_class;
      }
    int i, j;
    if (!any && cell_of(ce, &i, &j))
      for (int k = k0; k <= k1; ++k) grid.semantics[spec.index(i, j, k)] = b.occ_class;
  }
  return grid;
}

}  // namespace occ::gen
