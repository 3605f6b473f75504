// One keyframe into the Occ3D grid around the ego (ego at the centre heading +x), solid-world
// mode: static town by map lookup (each column shifted by its ground height relative to the
// ego's), thin columns (poles, trunks) and agent boxes drawn directly into voxels.
#pragma once

#include <vector>

#include "scenes/gen/static_world.h"
#include "scenes/gen/world_map.h"
#include "scenes/grid.h"

namespace occ::gen {

// An agent's box in the global frame, standing on the ground at height `base`.
struct SolidBox {
  OrientedBox footprint;
  double height = 1;
  uint8_t occ_class = 4;
  double base = 0;  // ground height under the box centre, metres
};

// Ego pose in the map: position of the ego frame's origin and heading; the ground height under
// it and where that ground lies in the ego frame (the ego frame is level, turned by yaw only).
struct EgoPose2 {
  Vec2 pos = Vec2::Zero();
  double yaw = 0;
  double ground = 0;           // global height of the ground under the ego origin
  double ground_z = kGroundZ;  // ego-frame z of that ground
  double to_ego_z(double world_z) const { return world_z - ground + ground_z; }
  Vec2 to_ego(const Vec2& world) const {
    const Vec2 d = world - pos;
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
  }
  Vec2 to_world(const Vec2& ego) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return pos + Vec2(c * ego.x() - s * ego.y(), s * ego.x() + c * ego.y());
  }
};

// Semantics only (masks are added by the sensors).
OccupancyGrid voxelise_frame(const WorldMap& map, const std::vector<ThinColumn>& columns,
                             const std::vector<SolidBox>& boxes, const EgoPose2& ego,
                             const GridSpec& spec = GridSpec::occ3d());

}  // namespace occ::gen
