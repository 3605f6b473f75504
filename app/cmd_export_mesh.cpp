// occ export-mesh: one occupancy frame as a 3D file (glTF, GLB, PLY, OBJ) for Blender, MeshLab
// and web viewers, with the ego vehicle and its future trajectory.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "exports/mesh_export.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "scenes/voxel_mesh.h"
#include "views/frame_ref.h"
#include "views/path_overlay.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct ExportMeshArgs {
  std::string frame;
  std::string output;
  std::string data;
  std::string palette = "occworld";
  std::string trajectory = "tube";
  float tube_radius = 0.15f;
  float trajectory_height = 0.3f;
  bool no_ego = false;
  bool per_face = false;
};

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

void run_export_mesh(const ExportMeshArgs& a) {
  auto t0 = std::chrono::steady_clock::now();
  fs::path out(a.output);
  MeshFormat format = mesh_format_for_path(out);  // fail on a bad extension before reading
  MeshExportOptions options;
  auto palette = parse_palette(a.palette);
  if (!palette) throw Error("--palette", "unknown palette '" + a.palette + "' (occworld, nuscenes)");
  options.palette = *palette;
  if (a.trajectory != "tube" && a.trajectory != "line" && a.trajectory != "none")
    throw Error("--trajectory", "expected tube, line or none, got '" + a.trajectory + "'");
  options.trajectory_style = a.trajectory == "line" ? MeshTrajectoryStyle::Polyline : MeshTrajectoryStyle::Tube;
  options.tube_radius = a.tube_radius;
  options.ego_vehicle = !a.no_ego;

  // Step 1: the frame and its surface mesh (exact voxel boundary, closed at the bottom).
  // FRAME: DATASET:SCENE:FRAME or a labels.npz; with --data also SCENE/FRAME (views/frame_ref.h).
  const views::LoadedFrame loaded = views::load_frame(views::parse_frame_ref(a.frame, a.data));
  const Frame* frame = loaded.frame();
  const OccupancyGrid& grid = loaded.grid;
  VoxelMeshOptions mesh_options;
  mesh_options.greedy = !a.per_face;
  mesh_options.bottom_faces = true;
  mesh_options.seal_epsilon = 0.0f;
  VoxelMesh mesh = build_voxel_mesh(grid, mesh_options);
  float ego_ground = ground_height(grid, 0.5f, 0.0f).value_or(grid.spec.origin.z() + grid.spec.voxel_size);
  options.ego_ground_z = ego_ground;

  // Step 2: the ego's future from the dataset, starting at the ego, riding on the ground.
  std::vector<MeshPolyline> trajectories;
  if (a.trajectory != "none" && frame) {
    // The true path's colour of every view (views/path_overlay.h); invalid waypoints skipped.
    MeshPolyline ego_future{"ego_future", {}, views::kTruthPathColor};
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
  MeshExportResult r = export_mesh(out, mesh, trajectories, options);
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::string files = r.files.front().string();
  for (size_t i = 1; i < r.files.size(); ++i) files += " + " + r.files[i].filename().string();
  std::printf("wrote %s (%s): %zu vertices, %zu triangles, %zu line segments, %d materials%s in %.0f ms\n",
              files.c_str(), std::string(mesh_format_name(format)).c_str(), r.vertices, r.triangles,
              r.line_segments, r.materials,
              trajectories.empty() ? (frame ? "" : " (no dataset: no trajectory)") : ", ego trajectory",
              ms);
}

}  // namespace

void add_export_mesh_command(CLI::App& app) {
  auto args = std::make_shared<ExportMeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export-mesh",
      "Export one occupancy frame as a 3D mesh (GLB, glTF, PLY or OBJ) in metres in the ego frame: "
      "the greedy voxel surface with one material per class (vertex colours in PLY), the ego "
      "vehicle and, for dataset frames, the ego's future trajectory. glTF is Y-up (the root node "
      "rotates the ego frame), PLY and OBJ keep z up.");
  cmd->add_option("frame", args->frame,
                  "DATASET:SCENE:FRAME (FRAME an index or a token), a labels.npz or a folder holding one, or "
                  "SCENE/FRAME with --data. A labels.npz inside a dataset (ROOT/gts/SCENE/TOKEN/) finds its "
                  "trajectory by itself. See docs/RENDERING.md, \"Frame references\".")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Output file; the extension picks the format: .glb, .gltf (+ .bin), .ply, .obj (+ .mtl)")
      ->required();
  cmd->add_option("--data", args->data, "Dataset root (holding occ_infos.json and gts/)");
  cmd->add_option("--palette", args->palette, "Class colours: occworld or nuscenes")->capture_default_str();
  cmd->add_option("--trajectory", args->trajectory,
                  "Ego future as tube, line (polyline; PLY falls back to tubes) or none")
      ->capture_default_str();
  cmd->add_option("--tube-radius", args->tube_radius, "Trajectory tube radius in metres")
      ->capture_default_str()
      ->check(CLI::Range(0.01f, 5.0f));
  cmd->add_option("--trajectory-height", args->trajectory_height, "Trajectory height above the ground, metres")
      ->capture_default_str();
  cmd->add_flag("--no-ego", args->no_ego, "Leave out the ego vehicle box");
  cmd->add_flag("--per-face", args->per_face,
                "One quad per exposed voxel face instead of greedy-merged rectangles (about 20x larger)");
  cmd->callback([args] { run_export_mesh(*args); });
}

}  // namespace occ::app
