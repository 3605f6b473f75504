// Voxel grids as triangle meshes of their exposed faces, merged greedily into rectangles per
// class and plane (the real Occ3D frame: 90k exposed faces become 30k quads in ~5 ms on one
// core, see docs/PERFORMANCE.md). Shared by the renderers and the mesh exporter.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "scenes/grid.h"

namespace occ {

struct VoxelMeshOptions {
  // Merge coplanar same-class faces into maximal rectangles; false emits one quad per face.
  bool greedy = true;
  // Faces on the grid's bottom boundary (z = origin.z, facing down) are never seen from above;
  // drop them for rendering, keep them for a closed exported mesh.
  bool bottom_faces = true;
  // Each merged quad is grown by this many metres along its plane so that quads meeting at a
  // T-junction overlap instead of leaving sub-pixel cracks (the mesh is "sealed", not
  // T-junction free). 0 gives the exact voxel boundary (for export).
  float seal_epsilon = 2e-4f;
};

// Positions and normals in metres, ego frame (the grid's own frame). Triangles are counter-
// clockwise seen from outside; triangle_class[t] is the label of the voxel that owns face t.
struct VoxelMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // per vertex (flat: the 4 vertices of a quad share one)
  std::vector<uint32_t> indices;         // 3 per triangle
  std::vector<uint8_t> triangle_class;   // 1 per triangle

  size_t triangle_count() const { return triangle_class.size(); }
  size_t vertex_count() const { return positions.size(); }
  bool empty() const { return triangle_class.empty(); }
};

// Mesh of grid.semantics; voxels labelled kFree are empty.
VoxelMesh build_voxel_mesh(const OccupancyGrid& grid, const VoxelMeshOptions& options = {});

// Mesh of any per-voxel label array over `spec` (spec.count() entries, C order like the grid);
// voxels equal to `empty_label` are empty. A face is exposed where its neighbour is empty or
// outside the grid; its class is the label of the occupied voxel. Used for diff and mask views,
// whose labels are not plain classes.
VoxelMesh build_voxel_mesh(const GridSpec& spec, const uint8_t* labels, uint8_t empty_label,
                           const VoxelMeshOptions& options = {});

}  // namespace occ
