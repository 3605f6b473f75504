// Occ3D's labelling pipeline, simulated (Tian et al., Occ3D, 2023): the ego's spinning LiDAR
// sweeps the town along the drive; hits on the static world are accumulated over all sweeps of
// the scene in the global frame, hits on each agent in that agent's own box frame (so a car seen
// from behind and later from the side keeps both faces); a keyframe's grid is then those hits
// moved into its ego frame and voxelised, each voxel labelled by the surface its hits came from.
// Voxels no ray ever hit stay free, so frames hold surfaces (one or two voxels thick walls, ground
// with holes where nothing was seen, a sparse far field), not solid worlds.
//
// Cost: a scene's hit set is built once (all sweeps), a keyframe is a transform + voxelisation of
// the hits near it. To keep generation fast, each sweep casts every `interleave`-th azimuth (the
// phase advancing sweep by sweep, so every `interleave` consecutive sweeps together make one full
// revolution), and the steep beams that hit the ground close by are thinned in azimuth to about
// `ground_spacing` between neighbouring hits (they would revisit the same voxels).
#pragma once

#include <cstdint>
#include <vector>

#include "scenes/gen/traffic.h"
#include "scenes/gen/voxelize.h"
#include "scenes/gen/world_map.h"
#include "scenes/grid.h"

namespace occ::gen {

struct SweepLidarOptions {
  int beams = 32;  // nuScenes' HDL-32E: 32 beams, +10.67 to -30.67 degrees
  double min_elevation_deg = -30.67, max_elevation_deg = 10.67;
  double mount_height = 1.84;     // above the ground under the ego origin
  double mount_forward = 0.94;    // ego-frame x of the sensor
  double sweep_hz = 20;           // sweeps per second (keyframes are every 10th at 2 Hz)
  int azimuth_steps = 1080;       // per full revolution (0.33 degrees)
  int interleave = 6;             // each sweep casts every interleave-th azimuth
  double ground_spacing = 0.12;   // thinning of steep beams, metres between hits on flat ground
  double max_range = 70;          // metres
  double vegetation_pass = 0.45;  // chance a ray passes through a 0.2 m cell of foliage
};

// The accumulated hits of one scene.
struct HitCloud {
  struct Point {
    float x, y, z;  // global frame, metres (centres of 0.1 m bins)
    uint8_t label;
  };
  struct BoxPoint {
    float u, v, w;  // box frame: along the heading from the centre, left, up from the base
    uint8_t label;
  };
  std::vector<Point> statics;  // grouped by tile, see tile_begin
  Vec2 tile_origin = Vec2::Zero();
  double tile_size = 12.8;
  int tiles_x = 0, tiles_y = 0;
  std::vector<uint32_t> tile_begin;           // tiles_x * tiles_y + 1 offsets into statics
  std::vector<std::vector<BoxPoint>> agents;  // per traffic.agents track
  uint64_t rays = 0;                          // rays cast (for benchmarks)
};

// `ego` holds the ego pose of every keyframe (2 Hz); sweeps in between interpolate it, and the
// agents' keyframe samples, linearly.
HitCloud accumulate_hits(const WorldMap& map, const TrafficResult& traffic,
                         const std::vector<EgoPose2>& ego, const SweepLidarOptions& options = {});

// The keyframe grid: hits near `ego` voxelised in its frame; `boxes` are the agents' boxes at
// that keyframe, in traffic.agents order.
OccupancyGrid voxelise_hits(const HitCloud& hits, const std::vector<SolidBox>& boxes,
                            const EgoPose2& ego, const GridSpec& spec = GridSpec::occ3d());

}  // namespace occ::gen
