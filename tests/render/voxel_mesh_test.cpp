// Greedy voxel meshing: exposed faces only, outward winding, exact covered area, merging.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <map>

#include "render_test_util.h"
#include "scenes/voxel_mesh.h"

namespace occ {
namespace {

VoxelMeshOptions exact() {
  VoxelMeshOptions o;
  o.seal_epsilon = 0.0f;
  return o;
}

// Sum of triangle areas per class.
std::map<int, double> area_by_class(const VoxelMesh& m) {
  std::map<int, double> a;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const auto& p0 = m.positions[m.indices[3 * t]];
    const auto& p1 = m.positions[m.indices[3 * t + 1]];
    const auto& p2 = m.positions[m.indices[3 * t + 2]];
    a[m.triangle_class[t]] += 0.5 * double((p1 - p0).cross(p2 - p0).norm());
  }
  return a;
}

TEST(VoxelMesh, SingleVoxelIsAClosedOutwardCube) {
  OccupancyGrid g = OccupancyGrid::empty();
  g.at(10, 20, 3) = 4;
  const VoxelMesh m = build_voxel_mesh(g, exact());
  ASSERT_EQ(m.triangle_count(), 12u);
  const Eigen::Vector3f centre = g.spec.voxel_center(10, 20, 3);
  for (size_t t = 0; t < 12; ++t) {
    EXPECT_EQ(m.triangle_class[t], 4);
    const auto& p0 = m.positions[m.indices[3 * t]];
    const auto& p1 = m.positions[m.indices[3 * t + 1]];
    const auto& p2 = m.positions[m.indices[3 * t + 2]];
    const Eigen::Vector3f n = (p1 - p0).cross(p2 - p0).normalized();
    // Counter-clockwise from outside: the winding normal matches the stored normal and points
    // away from the voxel centre.
    EXPECT_GT(n.dot(m.normals[m.indices[3 * t]]), 0.999f);
    EXPECT_GT(n.dot(p0 - centre), 0.0f);
  }
  EXPECT_NEAR(area_by_class(m)[4], 6 * 0.16, 1e-5);
}

TEST(VoxelMesh, FullLayerMergesIntoOneQuadPerSide) {
  OccupancyGrid g = OccupancyGrid::empty();
  for (int i = 0; i < g.spec.nx; ++i)
    for (int j = 0; j < g.spec.ny; ++j) g.at(i, j, 0) = 11;
  EXPECT_EQ(build_voxel_mesh(g, exact()).triangle_count(), 12u);
  VoxelMeshOptions no_bottom = exact();
  no_bottom.bottom_faces = false;
  EXPECT_EQ(build_voxel_mesh(g, no_bottom).triangle_count(), 10u);
}

TEST(VoxelMesh, EmptyGridGivesEmptyMesh) {
  EXPECT_TRUE(build_voxel_mesh(OccupancyGrid::empty()).empty());
}

TEST(VoxelMesh, HiddenFacesBetweenDifferentClassesAreDropped) {
  OccupancyGrid g = OccupancyGrid::empty();
  g.at(5, 5, 5) = 1;
  g.at(6, 5, 5) = 2;
  const auto a = area_by_class(build_voxel_mesh(g, exact()));
  EXPECT_NEAR(a.at(1), 5 * 0.16, 1e-5);
  EXPECT_NEAR(a.at(2), 5 * 0.16, 1e-5);
}

// Greedy merging covers exactly the exposed faces, class by class, with far fewer triangles.
TEST(VoxelMesh, GreedyCoversTheSameAreaAsPerFaceOnTheRealSample) {
  const OccupancyGrid g = read_labels_npz(test::sample_labels());
  VoxelMeshOptions per_face = exact();
  per_face.greedy = false;
  const VoxelMesh greedy = build_voxel_mesh(g, exact());
  const VoxelMesh faces = build_voxel_mesh(g, per_face);
  EXPECT_LT(greedy.triangle_count() * 2, faces.triangle_count());
  const auto ag = area_by_class(greedy), af = area_by_class(faces);
  ASSERT_EQ(ag.size(), af.size());
  for (const auto& [cls, area] : af) EXPECT_NEAR(ag.at(cls), area, 1e-3 * area) << cls;
  // Exposed faces per class = 0.16 m^2 each: the per-face mesh has 2 triangles per face.
  EXPECT_NEAR(
      af.at(16),
      0.16 * double(std::count(faces.triangle_class.begin(), faces.triangle_class.end(), 16)) / 2,
      1e-2);
}

TEST(VoxelMesh, SealingGrowsQuadsSlightly) {
  OccupancyGrid g = OccupancyGrid::empty();
  g.at(10, 20, 3) = 4;
  VoxelMeshOptions sealed;
  sealed.seal_epsilon = 1e-3f;
  const auto a = area_by_class(build_voxel_mesh(g, sealed));
  EXPECT_NEAR(a.at(4), 6 * 0.402 * 0.402, 1e-5);
}

TEST(VoxelMesh, RejectsMismatchedGrid) {
  OccupancyGrid g = OccupancyGrid::empty();
  g.semantics.resize(10);
  EXPECT_THROW(build_voxel_mesh(g), Error);
}

}  // namespace
}  // namespace occ
