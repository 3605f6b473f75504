// The procedural 4D driving-world generator: a seeded town (roads, sidewalks, buildings,
// vegetation, road works), traffic of all ten nuScenes classes and an ego drive, voxelised per
// keyframe into the Occ3D grid with LiDAR and camera visibility masks, written in the Occ3D
// layout. Same seed and options => byte-identical output, whatever the thread count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ {

// How a frame's labels are made. Lidar (the default) is Occ3D's pipeline: accumulated LiDAR hits
// of the scene's sweeps, voxelised (surfaces only, unseen voxels free). Solid voxelises the
// modelled world itself (filled objects, ground everywhere), for tests and pictures.
enum class LabelMode { Lidar, Solid };

struct GeneratorOptions {
  int scenes = 10;
  int frames = 40;  // keyframes per scene at 2 Hz (40 = 20 s, like nuScenes)
  uint64_t seed = 0;
  double val_ratio = 0.2;  // share of scenes in the "val" split, the rest is "train"
  int threads = 0;         // 0 = all hardware threads
  bool lidar_mask = true;
  bool camera_mask = true;
  LabelMode labels = LabelMode::Lidar;
  int lidar_beams = 32;
  int sweep_interleave = 6;  // Lidar labels: each 20 Hz sweep casts every n-th azimuth
  double camera_step_deg = 0.6;  // camera ray spacing, degrees (~0.4 m at 40 m)
  double vehicle_density = 1.0, pedestrian_density = 1.0, parked_density = 1.0;
  std::string scene_prefix = "scene-";

  // Throws occ::Error naming the bad option.
  void validate() const;
};

struct GeneratorProgress {
  int frames_done = 0, frames_total = 0;
  int scenes_done = 0, scenes_total = 0;
};
using ProgressFn = std::function<void(const GeneratorProgress&)>;

// Generates the dataset into `out` (gts/<scene>/<token>/labels.npz and the info JSON, each
// written atomically) and returns its index. `progress` is called (serialised) after every frame.
Dataset generate_dataset(const GeneratorOptions& options, const std::filesystem::path& out,
                         const ProgressFn& progress = {});

// One scene in memory, frames and their grids in order (for tests, benchmarks and previews).
struct GeneratedScene {
  Scene scene;
  std::vector<OccupancyGrid> grids;
};
GeneratedScene generate_scene(const GeneratorOptions& options, int scene_index);

}  // namespace occ
