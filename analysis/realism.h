// How much a set of Occ3D frames looks like real Occ3D ground truth: per-frame statistics that
// separate accumulated-LiDAR surfaces from solid worlds (occupancy, BEV pillar coverage, voxels
// buried inside solids, where the ground lies, class shares), summarised over frames and printed
// beside a reference (real frames). Used by `occ info --realism` and the generator's tests.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "scenes/classes.h"
#include "scenes/grid.h"

namespace occ {

struct FrameRealism {
  double occupied_pct = 0;        // occupied voxels, % of all
  double pillars_pct = 0;         // BEV (x, y) columns with any occupied voxel, % of all columns
  double ground_pillars_pct = 0;  // columns with a ground-class voxel (driveable, other flat,
                                  // sidewalk, terrain), % of all columns
  double enclosed_pct = 0;        // occupied voxels whose 6 neighbours are all occupied (grid
                                  // borders count as free), % of occupied
  int ground_layer = -1;          // z layer holding most ground-class voxels, -1 without ground
  std::array<uint64_t, kNumClasses> classes{};  // voxels per class
};

FrameRealism frame_realism(const OccupancyGrid& grid);

struct RealismStat {
  double mean = 0, min = 0, max = 0;
};

struct RealismSummary {
  size_t frames = 0;
  RealismStat occupied_pct, pillars_pct, ground_pillars_pct, enclosed_pct;
  std::array<size_t, 32> ground_layer_frames{};       // frames whose most-ground layer is z
  std::array<double, kNumClasses> class_share_pct{};  // % of occupied voxels, pooled over frames
};

RealismSummary summarise(const std::vector<FrameRealism>& frames);

// Frames of `path`: a labels.npz, a folder holding one, or a dataset folder (then up to
// `sample` frames evenly spaced through it). Throws occ::Error naming the path when it is none.
std::vector<FrameRealism> realism_of_path(const std::filesystem::path& path, int sample);

// The realism table: one column for `data`, and one for `against` when given.
std::string format_realism(const RealismSummary& data, const std::string& data_name,
                           const RealismSummary* against = nullptr,
                           const std::string& against_name = {});

// The most frequent most-ground layer ("layer holding most ground" over frames), -1 when none.
int typical_ground_layer(const RealismSummary& s);

}  // namespace occ
