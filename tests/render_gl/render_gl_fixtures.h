// Scenes shared by the GL backend's tests: the real Occ3D sample, an empty and a full grid, and
// a grid with a single voxel.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "render/render_scene.h"
#include "scenes/grid.h"

namespace occ::test {

inline std::filesystem::path occ3d_sample_path() {
  return std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
}

// The real frame, or an empty optional when the shared data is not checked out.
std::optional<OccupancyGrid> load_occ3d_sample();

// Every voxel labelled `label` (a solid 200x200x16 block).
OccupancyGrid full_grid(uint8_t label);

// One voxel (i, j, k) labelled `label`, everything else free.
OccupancyGrid single_voxel_grid(int i, int j, int k, uint8_t label);

// A scene with the two trajectories figures show (ground truth solid, prediction dashed).
RenderScene scene_with_trajectories(OccupancyGrid grid);

// Where tests leave their images for people to look at (build-gl/test_output/render_gl/...).
std::filesystem::path test_output_dir();
inline std::filesystem::path output_file(const std::string& name) {
  return test_output_dir() / name;
}

}  // namespace occ::test
