// Voxel scenes as 3D files for Blender, MeshLab and glTF viewers: the greedy surface mesh with
// one material per semantic class (vertex colours for PLY), trajectories as tubes or polylines
// and the ego vehicle, in metres in the ego frame. Written through assimp, atomically: every file
// of an export (the main file and its .bin or .mtl sidecar) appears complete or not at all.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scenes/classes.h"
#include "scenes/voxel_mesh.h"

namespace occ {

enum class MeshFormat {
  Glb,   // binary glTF 2.0, one self-contained file
  Gltf,  // glTF 2.0 JSON plus a .bin sidecar of the same stem
  Ply,   // ASCII PLY with per-vertex colours (MeshLab's native format)
  Obj,   // Wavefront OBJ plus a .mtl sidecar with one material per class
};

// Format from the extension (.glb, .gltf, .ply, .obj, any case); throws occ::Error naming the
// path for anything else.
MeshFormat mesh_format_for_path(const std::filesystem::path& path);
std::string_view mesh_format_name(MeshFormat format);

enum class MeshTrajectoryStyle {
  Tube,      // a closed triangle tube: visible in every viewer, survives every format
  Polyline,  // line segments (glTF LINES / OBJ `l`); PLY has no lines, so PLY falls back to tubes
};

// A trajectory to embed: points in metres in the ego frame, drawn in `color`.
struct MeshPolyline {
  std::string name;  // node name in the file, e.g. "ego_future"
  std::vector<Eigen::Vector3f> points;
  Rgb color{230, 30, 30};
};

struct MeshExportOptions {
  Palette palette = Palette::OccWorld;
  MeshTrajectoryStyle trajectory_style = MeshTrajectoryStyle::Tube;
  float tube_radius = 0.15f;  // metres
  int tube_sides = 12;
  bool ego_vehicle = true;    // a 4.084 x 1.85 x 1.6 m box at the origin, as the ST-P3 footprint
  float ego_ground_z = 0.0f;  // z of the ego box's bottom (the ground under the ego), metres
};

struct MeshExportResult {
  std::vector<std::filesystem::path> files;  // main file first, then sidecars
  size_t vertices = 0;
  size_t triangles = 0;
  size_t line_segments = 0;
  int meshes = 0;     // one per class present, plus trajectories and the ego vehicle
  int materials = 0;  // same
};

// Writes `mesh` (and the trajectories) to `path` in the format its extension names. glTF files
// are Y-up as the specification requires: the vertex data stays in the ego frame (z up) and the
// root node carries the rotation, so Blender's importer shows the scene upright with x forward.
// PLY and OBJ hold the ego frame as is (z up). Throws occ::Error naming the path on failure; no
// partial file is left behind.
MeshExportResult export_mesh(const std::filesystem::path& path, const VoxelMesh& mesh,
                             const std::vector<MeshPolyline>& trajectories = {},
                             const MeshExportOptions& options = {});

}  // namespace occ
