// Small indexed triangle/line meshes the mesh exporter adds beside the voxel surface: tubes
// along trajectories, polylines and boxes. Plain Eigen, no assimp, so tests can check them.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace occ::detail {

struct IndexedMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // unit length, one per position (empty for lines)
  std::vector<uint32_t> indices;         // 3 per triangle, or 2 per segment for lines
  bool lines = false;
};

// A closed tube of `radius` around the polyline (rotation-minimising frames, so it does not
// twist), with flat end caps. Consecutive duplicate points are dropped; fewer than two distinct
// points give an empty mesh.
IndexedMesh tube_mesh(const std::vector<Eigen::Vector3f>& points, float radius, int sides);

// Line segments between consecutive points.
IndexedMesh polyline_mesh(const std::vector<Eigen::Vector3f>& points);

// An axis-aligned box with flat-shaded faces (24 vertices, 12 triangles).
IndexedMesh box_mesh(const Eigen::Vector3f& min_corner, const Eigen::Vector3f& max_corner);

}  // namespace occ::detail
