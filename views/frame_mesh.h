// `occ export-mesh` as a function: one occupancy frame as a 3D file (glTF, GLB, PLY, OBJ) for
// Blender, MeshLab and web viewers, with the ego vehicle and its future trajectory. The command
// and the studio's glTF export both fill a FrameMeshJob.
#pragma once

#include <string>
#include <vector>

#include "exports/mesh_export.h"

namespace occ::views {

struct FrameMeshJob {
  std::string frame;  // a frame reference (views/frame_ref.h)
  std::string output;
  std::string data;  // --data: the dataset of SCENE/FRAME references
  std::string palette = "occworld";
  std::string trajectory = "tube";  // tube, line or none
  float tube_radius = 0.15f;
  float trajectory_height = 0.3f;
  bool no_ego = false;
  bool per_face = false;
};

struct FrameMeshResult {
  MeshExportResult files;
  MeshFormat format = MeshFormat::Glb;
  bool trajectory = false;  // the ego's future was written
  bool dataset_frame = false;
};

// Throws occ::Error naming the option or file.
FrameMeshResult export_frame_mesh(const FrameMeshJob& job);

// The job's `occ export-mesh` options (everything after "export-mesh").
std::vector<std::string> export_mesh_arguments(const FrameMeshJob& job);

}  // namespace occ::views
