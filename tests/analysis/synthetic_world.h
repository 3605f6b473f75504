// A small hand-built driving world for the analysis tests: a straight road along global x with
// sidewalks, buildings, trees, one parked car and one car driving at constant velocity, seen by an
// ego that drives along the road. Every frame's grid is the world sampled in that frame's ego
// frame, so the ground truth is exact and baselines can be reasoned about.
#pragma once

#include <filesystem>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ::testing {

struct SyntheticWorldOptions {
  int frames = 14;
  double ego_speed = 3.0;  // m/s along global x
  double ego_yaw = 0.0;    // heading in the world (radians)
  double car_speed = 8.0;  // the moving car, m/s along global x, in the lane at y = -3.5
  bool with_masks = true;  // mask_camera = a 60 m wide band ahead of the ego
};

// Builds the scene (agents, poses, ego futures) without writing anything.
Scene synthetic_scene(const std::string& name, const SyntheticWorldOptions& o = {});
// The grid of frame `f` of that scene.
OccupancyGrid synthetic_grid(const Scene& scene, int f, const SyntheticWorldOptions& o = {});
// Writes a dataset of `scenes` such scenes (all in split "val") under root; returns it as read
// back.
Dataset write_synthetic_dataset(const std::filesystem::path& root, int scenes = 1,
                                const SyntheticWorldOptions& o = {});

// A fresh empty temporary folder, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace occ::testing
