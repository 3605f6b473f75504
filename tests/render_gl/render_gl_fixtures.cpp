#include "render_gl_fixtures.h"

#include "scenes/occ3d_io.h"

namespace occ::test {

std::optional<OccupancyGrid> load_occ3d_sample() {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(occ3d_sample_path(), ec)) return std::nullopt;
  return read_labels_npz(occ3d_sample_path());
}

OccupancyGrid full_grid(uint8_t label) {
  OccupancyGrid grid = OccupancyGrid::empty();
  std::fill(grid.semantics.begin(), grid.semantics.end(), label);
  return grid;
}

OccupancyGrid single_voxel_grid(int i, int j, int k, uint8_t label) {
  OccupancyGrid grid = OccupancyGrid::empty();
  grid.at(i, j, k) = label;
  return grid;
}

RenderScene scene_with_trajectories(OccupancyGrid grid) {
  RenderScene scene;
  scene.grid = std::move(grid);
  TrajectoryOverlay truth;
  truth.label = "ground truth";
  truth.color = Rgb{0, 158, 115};
  for (int t = 1; t <= 6; ++t) truth.points.emplace_back(2.6f * t, 0.02f * t * t);
  TrajectoryOverlay predicted;
  predicted.label = "prediction";
  predicted.color = Rgb{230, 25, 75};
  predicted.style = TrajectoryStyle::Dashed;
  for (int t = 1; t <= 6; ++t) predicted.points.emplace_back(2.5f * t, 0.12f * t * t);
  scene.trajectories = {truth, predicted};
  return scene;
}

std::filesystem::path test_output_dir() {
  std::filesystem::path dir = std::filesystem::path(OCC_BINARY_DIR) / "test_output/render_gl";
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace occ::test
