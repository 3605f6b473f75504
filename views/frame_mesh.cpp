#include "views/frame_mesh.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "scenes/voxel_mesh.h"
#include "views/frame_ref.h"
#include "views/panel_text.h"
#include "views/path_overlay.h"

namespace occ::views {
namespace {
namespace fs = std::filesystem;

// Height of the ground (top of the flat classes) around metric (x, y), or nullopt where the
// columns nearby hold no ground voxel. Looks at a 5 x 5 column patch: the ego's own column is
// usually empty in Occ3D.
std::optional<float> ground_height(const OccupancyGrid& grid, float x, float y) {
  const GridSpec& s = grid.spec;
  int ci = int(std::floor((x - s.origin.x()) / s.voxel_size));
  int cj = int(std::floor((y - s.origin.y()) / s.voxel_size));
  std::optional<float> best;
  for (int i = ci - 2; i <= ci + 2; ++i)
    for (int j = cj - 2; j <= cj + 2; ++j)
      for (int k = s.nz - 1; k >= 0; --k) {
        if (!s.contains(i, j, k)) continue;
        uint8_t c = grid.at(i, j, k);
        if (c < 11 || c > 14) continue;  // driveable surface, other flat, sidewalk, terrain
        float top = s.origin.z() + float(k + 1) * s.voxel_size;
        if (top > 1.5f) continue;  // a flat class high up is not the ground under a car
        if (!best || top > *best) best = top;
        break;
      }
  return best;
}

}  // namespace

FrameMeshResult export_frame_mesh(const FrameMeshJob& a) {
  fs::path out(a.output);
  MeshFormat format = mesh_format_for_path(out);  // fail on a bad extension before reading
  MeshExportOptions options;
  auto palette = parse_palette(a.palette);
  if (!palette)
    throw Error("--palette", "unknown palette '" + a.palette + "' (occworld, nuscenes)");
  options.palette = *palette;
  if (a.trajectory != "tube" && a.trajectory != "line" && a.trajectory != "none")
    throw Error("--trajectory", "expected tube, line or none, got '" + a.trajectory + "'");
  options.trajectory_style =
      a.trajectory == "line" ? MeshTrajectoryStyle::Polyline : MeshTrajectoryStyle::Tube;
  options.tube_radius = a.tube_radius;
  options.ego_vehicle = !a.no_ego;

  // Step 1: the frame and its surface mesh (exact voxel boundary, closed at the bottom).
  // FRAME: DATASET:SCENE:FRAME or a labels.npz; with --data also SCENE/FRAME (views/frame_ref.h).
  const LoadedFrame loaded = load_frame(parse_frame_ref(a.frame, a.data));
  const Frame* frame = loaded.frame();
  const OccupancyGrid& grid = loaded.grid;
  VoxelMeshOptions mesh_options;
  mesh_options.greedy = !a.per_face;
  mesh_options.bottom_faces = true;
  mesh_options.seal_epsilon = 0.0f;
  VoxelMesh mesh = build_voxel_mesh(grid, mesh_options);
  float ego_ground =
      ground_height(grid, 0.5f, 0.0f).value_or(grid.spec.origin.z() + grid.spec.voxel_size);
  options.ego_ground_z = ego_ground;

  // Step 2: the ego's future from the dataset, starting at the ego, riding on the ground.
  std::vector<MeshPolyline> trajectories;
  if (a.trajectory != "none" && frame) {
    // The true path's colour of every view (views/path_overlay.h); invalid waypoints skipped.
    MeshPolyline ego_future{"ego_future", {}, kTruthPathColor};
    float z = ego_ground;
    ego_future.points.emplace_back(0.0f, 0.0f, z + a.trajectory_height);
    const Trajectory& tr = frame->ego_future;
    for (size_t t = 0; t < tr.points.size(); ++t) {
      if (t < tr.valid.size() && !tr.valid[t]) continue;
      float x = float(tr.points[t].x()), y = float(tr.points[t].y());
      z = ground_height(grid, x, y).value_or(z);
      ego_future.points.emplace_back(x, y, z + a.trajectory_height);
    }
    if (ego_future.points.size() >= 2) trajectories.push_back(std::move(ego_future));
  }

  // Step 3: write.
  FrameMeshResult result;
  result.format = format;
  result.dataset_frame = frame != nullptr;
  result.trajectory = !trajectories.empty();
  result.files = export_mesh(out, mesh, trajectories, options);
  return result;
}

std::vector<std::string> export_mesh_arguments(const FrameMeshJob& j) {
  std::vector<std::string> a{j.frame, "-o", j.output};
  if (!j.data.empty()) a.insert(a.end(), {"--data", j.data});
  a.insert(a.end(), {"--palette", j.palette, "--trajectory", j.trajectory, "--tube-radius",
                     exact(j.tube_radius), "--trajectory-height", exact(j.trajectory_height)});
  if (j.no_ego) a.push_back("--no-ego");
  if (j.per_face) a.push_back("--per-face");
  return a;
}

}  // namespace occ::views
