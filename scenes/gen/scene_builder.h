// Everything one generated scene is made of, before voxelisation: the road network, static
// objects, the simulated traffic and the rasterised map; and the per-keyframe products built
// from it (Frame records and voxel grids). Internal to the generator and its tests.
#pragma once

#include <string>

#include "scenes/gen/lidar_labels.h"
#include "scenes/gen/road_network.h"
#include "scenes/gen/static_world.h"
#include "scenes/gen/terrain.h"
#include "scenes/gen/traffic.h"
#include "scenes/gen/voxelize.h"
#include "scenes/gen/world_map.h"
#include "scenes/generator.h"

namespace occ::gen {

struct SceneWorld {
  RoadNetwork net;
  StaticWorld statics;
  TrafficResult traffic;
  Terrain terrain;
  WorldMap map;   // in LiDAR mode with the thin columns painted in
  HitCloud hits;  // LiDAR mode only: the scene's accumulated sweeps
};

SceneWorld build_scene_world(const GeneratorOptions& options, int scene_index);

// The ego frame's pose at keyframe f (origin 0.5 m behind the ego box centre, as the ST-P3
// collision footprint assumes), with the ground height under it.
EgoPose2 ego_pose(const SceneWorld& world, int f);
// Agent boxes at keyframe f, global frame.
std::vector<SolidBox> agent_boxes(const SceneWorld& world, int f);

Frame make_frame(const SceneWorld& world, const GeneratorOptions& options, int scene_index, int f);
OccupancyGrid make_grid(const SceneWorld& world, const GeneratorOptions& options, int f);

std::string scene_name(const GeneratorOptions& options, int scene_index);
std::string frame_token(uint64_t seed, int scene_index, int f);

}  // namespace occ::gen
