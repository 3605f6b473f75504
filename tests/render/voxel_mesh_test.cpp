// Greedy voxel meshing: exposed faces only, outward winding, exact covered area, merging.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <random>
#include <unordered_map>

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

// Cell key of one unit face: the axis it faces along, the side (+ or -), the plane and the two
// in-plane voxel coordinates (the other axes in increasing order).
uint64_t face_key(int axis, bool positive, int plane, int u, int v) {
  return (uint64_t(axis) << 62) | (uint64_t(positive) << 61) | (uint64_t(plane) << 40) |
         (uint64_t(u) << 20) | uint64_t(v);
}

// The exposed unit faces of a label grid and their classes, straight from the definition: a
// face is exposed where its voxel is occupied and the neighbour is empty or outside.
std::unordered_map<uint64_t, int> reference_faces(const GridSpec& spec,
                                                  const std::vector<uint8_t>& labels, uint8_t empty,
                                                  bool bottom_faces) {
  std::unordered_map<uint64_t, int> faces;
  const int n[3] = {spec.nx, spec.ny, spec.nz};
  auto label_at = [&](int i, int j, int k) -> int {
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) return empty;
    return labels[spec.index(i, j, k)];
  };
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const int c = label_at(i, j, k);
        if (c == empty) continue;
        const int ijk[3] = {i, j, k};
        for (int axis = 0; axis < 3; ++axis)
          for (int side = -1; side <= 1; side += 2) {
            int q[3] = {i, j, k};
            q[axis] += side;
            if (label_at(q[0], q[1], q[2]) != empty) continue;
            if (axis == 2 && side < 0 && k == 0 && !bottom_faces) continue;
            const int a = (axis + 1) % 3, b = (axis + 2) % 3;
            const int u = ijk[std::min(a, b)], v = ijk[std::max(a, b)];
            faces[face_key(axis, side > 0, ijk[axis] + (side > 0), u, v)] = c;
          }
      }
  return faces;
}

// Rasterises a mesh (built without sealing) into unit faces: every unit cell of every plane
// whose sample point lies inside a triangle gets that triangle's class, the side following the
// winding (counter-clockwise from outside). A cell covered twice fails the test.
void rasterise_faces(const GridSpec& spec, const VoxelMesh& m,
                     std::unordered_map<uint64_t, int>& faces) {
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    double p[3][3];
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a)
        p[c][a] =
            std::round((m.positions[m.indices[3 * t + c]][a] - spec.origin[a]) / spec.voxel_size);
    double e1[3], e2[3];
    for (int a = 0; a < 3; ++a) e1[a] = p[1][a] - p[0][a], e2[a] = p[2][a] - p[0][a];
    const double cross[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(cross[a]) > std::abs(cross[axis])) axis = a;
    ASSERT_TRUE(cross[(axis + 1) % 3] == 0 && cross[(axis + 2) % 3] == 0) << "not axis-aligned";
    ASSERT_TRUE(p[0][axis] == p[1][axis] && p[1][axis] == p[2][axis]);
    const int ua = std::min((axis + 1) % 3, (axis + 2) % 3), va = 3 - axis - ua;
    double lo_u = 1e9, hi_u = -1e9, lo_v = 1e9, hi_v = -1e9;
    for (const auto& q : p) {
      lo_u = std::min(lo_u, q[ua]), hi_u = std::max(hi_u, q[ua]);
      lo_v = std::min(lo_v, q[va]), hi_v = std::max(hi_v, q[va]);
    }
    auto edge = [&](const double* a, const double* b, double su, double sv) {
      return (b[ua] - a[ua]) * (sv - a[va]) - (b[va] - a[va]) * (su - a[ua]);
    };
    for (int u = int(lo_u); u < int(hi_u); ++u)
      for (int v = int(lo_v); v < int(hi_v); ++v) {
        // An off-centre sample never lies on a diagonal between lattice points.
        const double su = u + 0.3183, sv = v + 0.7071;
        const double w0 = edge(p[0], p[1], su, sv), w1 = edge(p[1], p[2], su, sv),
                     w2 = edge(p[2], p[0], su, sv);
        if (!((w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0))) continue;
        const uint64_t key = face_key(axis, cross[axis] > 0, int(p[0][axis]), u, v);
        ASSERT_TRUE(faces.emplace(key, m.triangle_class[t]).second)
            << "face covered twice, triangle " << t;
      }
  }
}

// Greedy and per-face meshes rasterised per plane cover exactly the exposed faces, each once,
// with its class and facing outwards: no gaps (cracks) and no overlaps, on the real frame, on a
// display-label variant with its own empty label, and on a random grid whose columns and rows
// span several 64-bit words.
TEST(VoxelMesh, GreedyAndPerFaceCoverExactlyTheExposedFaces) {
  const OccupancyGrid real = read_labels_npz(test::sample_labels());
  std::vector<uint8_t> relabelled(real.semantics.size());
  for (size_t v = 0; v < relabelled.size(); ++v)
    relabelled[v] = real.semantics[v] == kFree ? 0xFF : uint8_t(real.semantics[v] * 3 % 40);
  GridSpec odd;
  odd.nx = 37, odd.ny = 130, odd.nz = 70;
  std::vector<uint8_t> random(odd.count());
  std::mt19937 rng(7);
  for (auto& x : random) x = rng() % 5 == 0 ? uint8_t(rng() % 3) : 9;
  struct Case {
    const char* name;
    GridSpec spec;
    const std::vector<uint8_t>& labels;
    uint8_t empty;
  };
  const Case cases[] = {{"real", real.spec, real.semantics, kFree},
                        {"relabelled", real.spec, relabelled, 0xFF},
                        {"random", odd, random, 9}};
  for (const Case& c : cases)
    for (bool bottom : {true, false}) {
      SCOPED_TRACE(std::string(c.name) + (bottom ? " with bottom faces" : " without"));
      const auto want = reference_faces(c.spec, c.labels, c.empty, bottom);
      VoxelMeshOptions o = exact();
      o.bottom_faces = bottom;
      std::unordered_map<uint64_t, int> greedy, per_face;
      rasterise_faces(c.spec, build_voxel_mesh(c.spec, c.labels.data(), c.empty, o), greedy);
      o.greedy = false;
      const VoxelMesh per_face_mesh = build_voxel_mesh(c.spec, c.labels.data(), c.empty, o);
      EXPECT_EQ(per_face_mesh.triangle_count(), 2 * want.size());
      rasterise_faces(c.spec, per_face_mesh, per_face);
      EXPECT_TRUE(greedy == want) << greedy.size() << " faces covered, " << want.size()
                                  << " exposed";
      EXPECT_TRUE(per_face == want)
          << per_face.size() << " faces covered, " << want.size() << " exposed";
    }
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
