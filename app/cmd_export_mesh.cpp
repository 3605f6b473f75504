// occ export-mesh: one occupancy frame as a 3D file (glTF, GLB, PLY, OBJ) for Blender, MeshLab
// and web viewers, with the ego vehicle and its future trajectory.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "exports/mesh_export.h"
#include "views/frame_mesh.h"

namespace occ::app {
namespace {

void run_export_mesh(const views::FrameMeshJob& a) {
  auto t0 = std::chrono::steady_clock::now();
  const views::FrameMeshResult fm = views::export_frame_mesh(a);
  const MeshExportResult& r = fm.files;
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::string files = r.files.front().string();
  for (size_t i = 1; i < r.files.size(); ++i) files += " + " + r.files[i].filename().string();
  std::printf(
      "wrote %s (%s): %zu vertices, %zu triangles, %zu line segments, %d materials%s in %.0f ms\n",
      files.c_str(), std::string(mesh_format_name(fm.format)).c_str(), r.vertices, r.triangles,
      r.line_segments, r.materials,
      !fm.trajectory ? (fm.dataset_frame ? "" : " (no dataset: no trajectory)")
                     : ", ego trajectory",
      ms);
}

}  // namespace

void add_export_mesh_command(CLI::App& app) {
  auto args = std::make_shared<views::FrameMeshJob>();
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
