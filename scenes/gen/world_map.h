// The static town rasterised once per scene into a 2.5D map: for each 0.2 m map cell, the
// column of 16 Occ3D labels it contributes to a voxel grid (z layers above the cell's own ground,
// ground at layer 0), the ground class and the ground height (relief, terrain.h). Frames voxelise
// by looking cells up, so a frame costs ~0.2 ms of static work however complex the town is.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "scenes/gen/road_network.h"
#include "scenes/gen/static_world.h"
#include "scenes/gen/terrain.h"

namespace occ::gen {

constexpr int kColumnLayers = 16;     // Occ3D z layers
constexpr double kLayerHeight = 0.4;  // metres
// Ground surface height in the ego frame. The real Occ3D sample has its road in layer 0
// (z in [-1, -0.6)); the centre of layer k is 0.4 k metres above this surface.
constexpr double kGroundZ = -0.8;
// Layers covered by an object spanning [z0, z1] metres above the ground (voxel centres inside).
inline int first_layer(double z0) {
  return std::max(0, int(std::ceil(z0 / kLayerHeight - 1e-9)));
}
inline int last_layer(double z1) {
  return std::min(kColumnLayers - 1, int(std::floor(z1 / kLayerHeight + 1e-9)));
}

constexpr uint8_t kGroundBuilding = 255;  // ground class of a cell inside a building

class WorldMap {
 public:
  WorldMap() = default;
  WorldMap(const Region& region, double cell, const Terrain& terrain = {});

  const Region& region() const { return region_; }
  double cell() const { return cell_; }
  int width() const { return w_; }
  int height() const { return h_; }

  // Column for world point p; outside the map a plain terrain column.
  const uint8_t* column_at(const Vec2& p) const {
    const int cx = int(std::floor((p.x() - region_.min.x()) * inv_cell_));
    const int cy = int(std::floor((p.y() - region_.min.y()) * inv_cell_));
    if (cx < 0 || cy < 0 || cx >= w_ || cy >= h_) return outside_;
    return columns_.data() + (size_t(cy) * size_t(w_) + size_t(cx)) * kColumnLayers;
  }
  // Ground class at p (driveable_surface, sidewalk, other_flat, terrain) or kGroundBuilding.
  uint8_t ground_at(const Vec2& p) const;

  // Ground surface height at p, metres (outside the map: the terrain's field).
  double height_at(const Vec2& p) const {
    const int cx = int(std::floor((p.x() - region_.min.x()) * inv_cell_));
    const int cy = int(std::floor((p.y() - region_.min.y()) * inv_cell_));
    if (cx < 0 || cy < 0 || cx >= w_ || cy >= h_) return terrain_.base_at(p) + terrain_.verge_at(p);
    return height_[size_t(cy) * size_t(w_) + size_t(cx)];
  }
  float ground_height(int cx, int cy) const {
    return height_[size_t(cy) * size_t(w_) + size_t(cx)];
  }
  float& ground_height(int cx, int cy) { return height_[size_t(cy) * size_t(w_) + size_t(cx)]; }
  const uint8_t* column(int cx, int cy) const {
    return columns_.data() + (size_t(cy) * size_t(w_) + size_t(cx)) * kColumnLayers;
  }
  const Terrain& terrain() const { return terrain_; }

  uint8_t* column(int cx, int cy) {
    return columns_.data() + (size_t(cy) * size_t(w_) + size_t(cx)) * kColumnLayers;
  }
  uint8_t& ground(int cx, int cy) { return ground_[size_t(cy) * size_t(w_) + size_t(cx)]; }
  Vec2 cell_center(int cx, int cy) const {
    return region_.min + Vec2((cx + 0.5) * cell_, (cy + 0.5) * cell_);
  }

 private:
  Region region_;
  double cell_ = 0.2, inv_cell_ = 5;
  int w_ = 0, h_ = 0;
  std::vector<uint8_t> columns_;  // (h, w, 16)
  std::vector<uint8_t> ground_;   // (h, w)
  std::vector<float> height_;     // (h, w) ground surface height, metres
  Terrain terrain_;
  uint8_t outside_[kColumnLayers];
};

WorldMap rasterise_world(const RoadNetwork& net, const StaticWorld& world, const Region& region,
                         const Terrain& terrain = {}, double cell = 0.2);

// Draws the thin columns (poles, trunks) into the map as 0.4 m square columns, for the LiDAR
// simulation (which casts rays through the map; solid mode draws them per frame instead).
void paint_columns(WorldMap& map, const std::vector<ThinColumn>& columns);

}  // namespace occ::gen
