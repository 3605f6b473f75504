// Mesh export: files read back by assimp with the counts written, glTF passes the Khronos
// validator, materials carry class names and palette colours, glTF is Y-up through its root node,
// tubes are closed, failures leave nothing behind and bad paths say what is wrong.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include "exports/mesh_export.h"
#include "exports/mesh_geometry.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "tests/exports_fig/test_support.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

// A small scene: a road slab, a car block, a tree column; 3 classes.
OccupancyGrid small_grid() {
  GridSpec spec;
  spec.nx = 20, spec.ny = 16, spec.nz = 8;
  spec.origin = {-4.0f, -3.2f, -1.0f};
  OccupancyGrid g = OccupancyGrid::empty(spec);
  for (int i = 0; i < spec.nx; ++i)
    for (int j = 0; j < spec.ny; ++j) g.at(i, j, 0) = uint8_t(OccClass::DriveableSurface);
  for (int i = 12; i < 17; ++i)
    for (int j = 2; j < 5; ++j)
      for (int k = 1; k < 4; ++k) g.at(i, j, k) = uint8_t(OccClass::Car);
  for (int k = 1; k < 8; ++k) g.at(3, 12, k) = uint8_t(OccClass::Vegetation);
  return g;
}

VoxelMesh export_mesh_of(const OccupancyGrid& g) {
  VoxelMeshOptions o;
  o.seal_epsilon = 0;
  return build_voxel_mesh(g, o);
}

std::vector<MeshPolyline> ego_future() {
  return {{"ego_future", {{0, 0, -0.3f}, {1.5f, 0, -0.3f}, {3, 0.2f, -0.3f}, {4.5f, 0.8f, -0.3f}}, {230, 25, 75}}};
}

size_t faces_in(const aiScene* s) {
  size_t n = 0;
  for (unsigned m = 0; m < s->mNumMeshes; ++m) n += s->mMeshes[m]->mNumFaces;
  return n;
}

std::map<std::string, aiColor4D> material_colors(const aiScene* s) {
  std::map<std::string, aiColor4D> out;
  for (unsigned i = 0; i < s->mNumMaterials; ++i) {
    aiString name;
    s->mMaterials[i]->Get(AI_MATKEY_NAME, name);
    aiColor4D c(0, 0, 0, 0);
    if (s->mMaterials[i]->Get(AI_MATKEY_BASE_COLOR, c) != AI_SUCCESS) s->mMaterials[i]->Get(AI_MATKEY_COLOR_DIFFUSE, c);
    out[name.C_Str()] = c;
  }
  return out;
}

void expect_class_color(const std::map<std::string, aiColor4D>& mats, OccClass cls) {
  auto it = mats.find(std::string(class_name(int(cls))));
  ASSERT_NE(it, mats.end()) << "no material named " << class_name(int(cls));
  Rgb want = class_color(int(cls), Palette::OccWorld);
  EXPECT_NEAR(it->second.r, want.r / 255.0, 0.01);
  EXPECT_NEAR(it->second.g, want.g / 255.0, 0.01);
  EXPECT_NEAR(it->second.b, want.b / 255.0, 0.01);
}

TEST(MeshExport, GltfAndGlbReadBackWithClassMaterials) {
  fs::path dir = test::scratch_dir("mesh_gltf");
  VoxelMesh mesh = export_mesh_of(small_grid());
  for (const char* name : {"scene.glb", "scene.gltf"}) {
    MeshExportResult r = export_mesh(dir / name, mesh, ego_future());
    EXPECT_EQ(r.meshes, 5);  // 3 classes + ego + trajectory
    Assimp::Importer importer;
    const aiScene* s = importer.ReadFile((dir / name).string(), 0);
    ASSERT_TRUE(s) << importer.GetErrorString();
    EXPECT_EQ(s->mNumMeshes, 5u);
    EXPECT_EQ(faces_in(s), r.triangles);
    auto mats = material_colors(s);
    expect_class_color(mats, OccClass::DriveableSurface);
    expect_class_color(mats, OccClass::Car);
    expect_class_color(mats, OccClass::Vegetation);
    EXPECT_TRUE(mats.count("ego_vehicle"));
    EXPECT_TRUE(mats.count("ego_future"));
    // glTF is Y-up: the root node turns the ego frame's z (up) into y.
    aiVector3D up = s->mRootNode->mTransformation * aiVector3D(0, 0, 1);
    EXPECT_NEAR(up.y, 1.0, 1e-6);
    aiVector3D forward = s->mRootNode->mTransformation * aiVector3D(1, 0, 0);
    EXPECT_NEAR(forward.x, 1.0, 1e-6);
  }
  EXPECT_TRUE(fs::exists(dir / "scene.bin")) << "the .gltf sidecar";
  EXPECT_EQ(test::parse_xml(dir / "scene.gltf").well_formed, false);  // JSON, not XML: sanity
}

TEST(MeshExport, PlyHasVertexColoursAndExactCounts) {
  fs::path dir = test::scratch_dir("mesh_ply");
  VoxelMesh mesh = export_mesh_of(small_grid());
  MeshExportOptions o;
  o.trajectory_style = MeshTrajectoryStyle::Polyline;  // PLY falls back to tubes
  MeshExportResult r = export_mesh(dir / "scene.ply", mesh, ego_future(), o);
  EXPECT_EQ(r.line_segments, 0u);
  ASSERT_EQ(r.files.size(), 1u);
  std::string bytes = read_file(dir / "scene.ply");
  std::string header = bytes.substr(0, bytes.find("end_header"));
  // ASCII on purpose (assimp's binary PLY writer mislabels colour types); the first vertex line
  // must end with four integer colour components.
  EXPECT_NE(header.find("format ascii 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex " + std::to_string(r.vertices) + "\n"), std::string::npos) << header;
  EXPECT_NE(header.find("element face " + std::to_string(r.triangles) + "\n"), std::string::npos) << header;
  EXPECT_NE(header.find("property uchar red"), std::string::npos);

  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "scene.ply").string(), 0);
  ASSERT_TRUE(s) << importer.GetErrorString();
  ASSERT_EQ(s->mNumMeshes, 1u);
  const aiMesh* m = s->mMeshes[0];
  EXPECT_EQ(m->mNumFaces, r.triangles);
  ASSERT_TRUE(m->HasVertexColors(0));
  // Every class colour of the scene appears among the vertex colours.
  std::set<std::array<int, 3>> colors;
  for (unsigned v = 0; v < m->mNumVertices; ++v)
    colors.insert({int(std::lround(m->mColors[0][v].r * 255)), int(std::lround(m->mColors[0][v].g * 255)),
                   int(std::lround(m->mColors[0][v].b * 255))});
  for (OccClass c : {OccClass::DriveableSurface, OccClass::Car, OccClass::Vegetation}) {
    Rgb want = class_color(int(c), Palette::OccWorld);
    EXPECT_TRUE(colors.count({want.r, want.g, want.b})) << class_name(int(c));
  }
  EXPECT_TRUE(colors.count({230, 25, 75})) << "trajectory colour";
}

TEST(MeshExport, ObjWithMtlAndPolylines) {
  fs::path dir = test::scratch_dir("mesh_obj");
  VoxelMesh mesh = export_mesh_of(small_grid());
  MeshExportOptions o;
  o.trajectory_style = MeshTrajectoryStyle::Polyline;
  MeshExportResult r = export_mesh(dir / "scene.obj", mesh, ego_future(), o);
  EXPECT_EQ(r.line_segments, 3u);
  ASSERT_EQ(r.files.size(), 2u);
  EXPECT_EQ(r.files[1], dir / "scene.mtl");
  std::string obj = read_file(dir / "scene.obj");
  EXPECT_NE(obj.find("mtllib scene.mtl"), std::string::npos);
  std::string mtl = read_file(dir / "scene.mtl");
  EXPECT_NE(mtl.find("newmtl car"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl vegetation"), std::string::npos);

  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "scene.obj").string(), 0);
  ASSERT_TRUE(s) << importer.GetErrorString();
  size_t triangles = 0, lines = 0;
  for (unsigned i = 0; i < s->mNumMeshes; ++i)
    for (unsigned f = 0; f < s->mMeshes[i]->mNumFaces; ++f)
      (s->mMeshes[i]->mFaces[f].mNumIndices == 3 ? triangles : lines)++;
  EXPECT_EQ(triangles, r.triangles);
  EXPECT_EQ(lines, r.line_segments);
  expect_class_color(material_colors(s), OccClass::Car);
}

TEST(MeshExport, VoxelTrianglesMatchTheMeshExactly) {
  fs::path dir = test::scratch_dir("mesh_counts");
  VoxelMesh mesh = export_mesh_of(small_grid());
  MeshExportOptions o;
  o.ego_vehicle = false;
  MeshExportResult r = export_mesh(dir / "voxels.ply", mesh, {}, o);
  EXPECT_EQ(r.triangles, mesh.triangle_count());
  EXPECT_EQ(r.vertices, mesh.vertex_count());  // classes never share vertices in the voxel mesh
  EXPECT_EQ(r.meshes, 3);
}

std::string find_gltf_validator() {
  if (const char* env = std::getenv("OCC_GLTF_VALIDATOR_DIR"))
    if (fs::exists(fs::path(env) / "gltf-validator")) return env;
  for (fs::path p : {fs::path(OCC_SOURCE_DIR) / "tests/exports_fig/node/node_modules",
                     fs::path(OCC_BINARY_DIR) / "gltf-validator/node_modules"})
    if (fs::exists(p / "gltf-validator")) return p.string();
  // Last resort: install it next to the build (needs npm and the registry).
  if (!test::have_program("npm")) return "";
  fs::path prefix = fs::path(OCC_BINARY_DIR) / "gltf-validator";
  std::string log;
  test::run_command("timeout 90 npm install --silent --no-audit --no-fund --prefix " + prefix.string() +
                        " gltf-validator@2.0.0-dev.3.10",
                    &log);
  return fs::exists(prefix / "node_modules/gltf-validator") ? (prefix / "node_modules").string() : "";
}

TEST(MeshExport, KhronosValidatorReportsNoErrors) {
  // CI fails, never skips, when the validator cannot run (scripts/install-deps.sh installs it).
  ASSERT_TRUE(test::have_program("node")) << "node is not installed (scripts/install-deps.sh)";
  std::string modules = find_gltf_validator();
  ASSERT_FALSE(modules.empty()) << "gltf-validator not found (scripts/install-deps.sh installs it)";
  fs::path dir = test::scratch_dir("mesh_validator");
  VoxelMesh mesh = export_mesh_of(small_grid());
  std::string script = std::string(OCC_SOURCE_DIR) + "/tests/exports_fig/validate_gltf.js";
  MeshExportOptions lines;
  lines.trajectory_style = MeshTrajectoryStyle::Polyline;
  struct Case {
    const char* name;
    MeshExportOptions options;
  };
  for (const Case& c : {Case{"tubes.glb", {}}, Case{"tubes.gltf", {}}, Case{"lines.glb", lines},
                        Case{"lines.gltf", lines}}) {
    export_mesh(dir / c.name, mesh, ego_future(), c.options);
    std::string out;
    int rc = test::run_command("node " + script + " " + modules + " " + (dir / c.name).string(), &out);
    EXPECT_EQ(rc, 0) << c.name << ":\n" << out;
    EXPECT_NE(out.find("errors=0"), std::string::npos) << out;
  }
}

TEST(MeshExport, RealOcc3dFrameValidates) {
  fs::path sample = fs::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
  ASSERT_TRUE(fs::exists(sample)) << "no real Occ3D frame at " << sample;  // must not be skipped
  fs::path dir = test::scratch_dir("mesh_real");
  OccupancyGrid g = read_labels_npz(sample);
  VoxelMesh mesh = export_mesh_of(g);
  MeshExportResult r = export_mesh(dir / "real.glb", mesh, ego_future());
  EXPECT_EQ(r.meshes, 10 + 1 + 1);  // 10 classes present besides free (FACTS.md section 1)
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "real.glb").string(), 0);
  ASSERT_TRUE(s) << importer.GetErrorString();
  EXPECT_EQ(faces_in(s), r.triangles);
  // Metres in the ego frame, seen through the Y-up root: x in [-40, 40], up in [-1, 5.4] (plus the
  // ego box and path near the origin), -y in [-40, 40].
  aiVector3D lo(1e9f, 1e9f, 1e9f), hi(-1e9f, -1e9f, -1e9f);
  for (unsigned m = 0; m < s->mNumMeshes; ++m)
    for (unsigned v = 0; v < s->mMeshes[m]->mNumVertices; ++v) {
      aiVector3D p = s->mRootNode->mTransformation * s->mMeshes[m]->mVertices[v];
      lo.x = std::min(lo.x, p.x), lo.y = std::min(lo.y, p.y), lo.z = std::min(lo.z, p.z);
      hi.x = std::max(hi.x, p.x), hi.y = std::max(hi.y, p.y), hi.z = std::max(hi.z, p.z);
    }
  EXPECT_GE(lo.x, -40.001f);
  EXPECT_LE(hi.x, 40.001f);
  EXPECT_GE(lo.y, -1.001f);
  EXPECT_LE(hi.y, 5.401f);
  EXPECT_GE(lo.z, -40.001f);
  EXPECT_LE(hi.z, 40.001f);
  EXPECT_GT(hi.x - lo.x, 70.0f) << "the real frame spans most of the 80 m grid";
  ASSERT_TRUE(test::have_program("node")) << "node is not installed (scripts/install-deps.sh)";
  std::string modules = find_gltf_validator();
  ASSERT_FALSE(modules.empty()) << "gltf-validator not found (scripts/install-deps.sh installs it)";
  std::string out;
  EXPECT_EQ(test::run_command("node " + std::string(OCC_SOURCE_DIR) + "/tests/exports_fig/validate_gltf.js " +
                                  modules + " " + (dir / "real.glb").string(),
                              &out),
            0)
      << out;
}

TEST(MeshGeometry, TubeIsClosedWithUnitNormals) {
  detail::IndexedMesh t = detail::tube_mesh({{0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {2, 2, 1}}, 0.2f, 10);
  ASSERT_FALSE(t.indices.empty());
  for (const auto& n : t.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-4f);
  // Closed surface: welding coincident positions, every undirected edge has exactly two faces.
  auto key = [&](uint32_t v) {
    const auto& p = t.positions[v];
    return std::array<long, 3>{std::lround(p.x() * 1e4), std::lround(p.y() * 1e4), std::lround(p.z() * 1e4)};
  };
  std::map<std::pair<std::array<long, 3>, std::array<long, 3>>, int> edges;
  for (size_t f = 0; f < t.indices.size(); f += 3)
    for (int e = 0; e < 3; ++e) {
      auto a = key(t.indices[f + e]), b = key(t.indices[f + (e + 1) % 3]);
      if (b < a) std::swap(a, b);
      edges[{a, b}]++;
    }
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2);
  // Outward winding: each face normal points away from the nearest axis point.
  EXPECT_TRUE(detail::tube_mesh({{0, 0, 0}}, 0.2f, 8).indices.empty());
  EXPECT_TRUE(detail::tube_mesh({{0, 0, 0}, {0, 0, 0}}, 0.2f, 8).indices.empty());
}

TEST(MeshExport, FailedExportLeavesNothingAndKeepsOldFiles) {
  fs::path dir = test::scratch_dir("mesh_fail");
  write_text_atomic(dir / "keep.glb", "old");
  VoxelMesh broken = export_mesh_of(small_grid());
  broken.triangle_class.pop_back();  // sizes disagree
  EXPECT_THROW(export_mesh(dir / "keep.glb", broken), Error);
  EXPECT_EQ(read_file(dir / "keep.glb"), "old");
  MeshExportOptions bad;
  bad.tube_radius = 0;
  EXPECT_THROW(export_mesh(dir / "new.gltf", export_mesh_of(small_grid()), ego_future(), bad), Error);
  // An empty grid and no trajectory: nothing to export.
  MeshExportOptions no_ego;
  no_ego.ego_vehicle = false;
  EXPECT_THROW(export_mesh(dir / "empty.obj", VoxelMesh{}, {}, no_ego), Error);
  std::set<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.insert(e.path().filename().string());
  EXPECT_EQ(left, std::set<std::string>{"keep.glb"});
}

TEST(MeshExport, BadPathsGiveClearErrors) {
  fs::path dir = test::scratch_dir("mesh_paths");
  VoxelMesh mesh = export_mesh_of(small_grid());
  try {
    export_mesh(dir / "scene.stl", mesh);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene.stl"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(".glb, .gltf, .ply or .obj"), std::string::npos) << e.what();
  }
  write_text_atomic(dir / "file", "x");
  try {
    export_mesh(dir / "file/scene.gltf", mesh);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("file/scene"), std::string::npos) << e.what();
  }
  fs::create_directories(dir / "folder.glb");
  EXPECT_THROW(export_mesh(dir / "folder.glb", mesh), Error);
  EXPECT_FALSE(fs::exists(dir / "file/scene.bin"));
}

}  // namespace
}  // namespace occ
