#include "exports/mesh_export.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <memory>
#include <optional>

#include <assimp/material.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include "exports/assimp_memory_io.h"
#include "exports/mesh_geometry.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {
namespace fs = std::filesystem;

namespace {

// One node of the exported scene: a mesh with one material.
struct Part {
  std::string name;      // node and mesh name
  std::string material;  // material name (class names for voxel parts)
  Rgb color;
  float roughness = 0.85f;
  detail::IndexedMesh mesh;
};

// Step 1 helper: the voxel mesh split by class, each part with its own compact vertex set.
std::vector<Part> voxel_parts(const VoxelMesh& mesh, Palette palette) {
  std::vector<Part> parts;
  if (mesh.indices.size() != 3 * mesh.triangle_class.size() ||
      mesh.normals.size() != mesh.positions.size())
    throw Error("voxel mesh", "inconsistent sizes (indices, normals, classes)");
  std::vector<int64_t> remap(mesh.positions.size(), -1);
  for (int cls = 0; cls < kNumClasses; ++cls) {
    Part part;
    for (size_t t = 0; t < mesh.triangle_class.size(); ++t) {
      if (mesh.triangle_class[t] != cls) continue;
      for (int c = 0; c < 3; ++c) {
        uint32_t v = mesh.indices[3 * t + c];
        if (v >= mesh.positions.size()) throw Error("voxel mesh", "index out of range");
        if (remap[v] < 0) {
          remap[v] = int64_t(part.mesh.positions.size());
          part.mesh.positions.push_back(mesh.positions[v]);
          part.mesh.normals.push_back(mesh.normals[v]);
        }
        part.mesh.indices.push_back(uint32_t(remap[v]));
      }
    }
    if (part.mesh.indices.empty()) continue;
    std::fill(remap.begin(), remap.end(), -1);
    part.name = "voxels_" + std::string(class_name(cls));
    part.material = std::string(class_name(cls));
    part.color = class_color(cls, palette);
    parts.push_back(std::move(part));
  }
  return parts;
}

aiMaterial* make_material(const Part& part) {
  auto* m = new aiMaterial();
  aiString name(part.material);
  m->AddProperty(&name, AI_MATKEY_NAME);
  aiColor4D c(part.color.r / 255.f, part.color.g / 255.f, part.color.b / 255.f, 1.f);
  aiColor3D c3(c.r, c.g, c.b);
  m->AddProperty(&c3, 1, AI_MATKEY_COLOR_DIFFUSE);  // OBJ Kd, PLY, legacy importers
  m->AddProperty(&c, 1, AI_MATKEY_BASE_COLOR);      // glTF pbrMetallicRoughness.baseColorFactor
  float metallic = 0.f, roughness = part.roughness;
  m->AddProperty(&metallic, 1, AI_MATKEY_METALLIC_FACTOR);
  m->AddProperty(&roughness, 1, AI_MATKEY_ROUGHNESS_FACTOR);
  int two_sided = part.mesh.lines ? 1 : 0;
  m->AddProperty(&two_sided, 1, AI_MATKEY_TWOSIDED);
  return m;
}

aiMesh* make_mesh(const Part& part, unsigned material_index, bool vertex_colors) {
  const auto& src = part.mesh;
  auto* m = new aiMesh();
  m->mName = aiString(part.name);
  m->mMaterialIndex = material_index;
  m->mPrimitiveTypes = src.lines ? aiPrimitiveType_LINE : aiPrimitiveType_TRIANGLE;
  m->mNumVertices = unsigned(src.positions.size());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned v = 0; v < m->mNumVertices; ++v)
    m->mVertices[v] = aiVector3D(src.positions[v].x(), src.positions[v].y(), src.positions[v].z());
  if (!src.normals.empty()) {
    m->mNormals = new aiVector3D[m->mNumVertices];
    for (unsigned v = 0; v < m->mNumVertices; ++v)
      m->mNormals[v] = aiVector3D(src.normals[v].x(), src.normals[v].y(), src.normals[v].z());
  }
  if (vertex_colors) {
    m->mColors[0] = new aiColor4D[m->mNumVertices];
    aiColor4D c(part.color.r / 255.f, part.color.g / 255.f, part.color.b / 255.f, 1.f);
    std::fill(m->mColors[0], m->mColors[0] + m->mNumVertices, c);
  }
  unsigned per_face = src.lines ? 2 : 3;
  m->mNumFaces = unsigned(src.indices.size() / per_face);
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    aiFace& face = m->mFaces[f];
    face.mNumIndices = per_face;
    face.mIndices = new unsigned[per_face];
    for (unsigned c = 0; c < per_face; ++c) face.mIndices[c] = src.indices[per_face * f + c];
  }
  return m;
}

// Step 2: the assimp scene: a root node (carrying glTF's Y-up rotation) with one child per part.
std::unique_ptr<aiScene> make_scene(const std::vector<Part>& parts, MeshFormat format) {
  auto scene = std::make_unique<aiScene>();
  bool vertex_colors = format == MeshFormat::Ply;
  scene->mRootNode = new aiNode("occ_scene");
  if (format == MeshFormat::Glb || format == MeshFormat::Gltf) {
    // Ego (x fwd, y left, z up) -> glTF (x, z, -y): x stays forward, z becomes glTF's up.
    scene->mRootNode->mTransformation = aiMatrix4x4(1, 0, 0, 0,   //
                                                    0, 0, 1, 0,   //
                                                    0, -1, 0, 0,  //
                                                    0, 0, 0, 1);
  }
  unsigned n = unsigned(parts.size());
  scene->mNumMeshes = n;
  scene->mMeshes = new aiMesh*[n];
  scene->mNumMaterials = n;
  scene->mMaterials = new aiMaterial*[n];
  scene->mRootNode->mNumChildren = n;
  scene->mRootNode->mChildren = new aiNode*[n];
  for (unsigned i = 0; i < n; ++i) {
    scene->mMaterials[i] = make_material(parts[i]);
    scene->mMeshes[i] = make_mesh(parts[i], i, vertex_colors);
    auto* node = new aiNode(parts[i].name);
    node->mParent = scene->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{i};
    scene->mRootNode->mChildren[i] = node;
  }
  return scene;
}

const char* assimp_format_id(MeshFormat f) {
  switch (f) {
    case MeshFormat::Glb:
      return "glb2";
    case MeshFormat::Gltf:
      return "gltf2";
    // ASCII: assimp 5.2.5's binary PLY writer declares uchar colours but writes floats, which
    // MeshLab (and assimp itself) then read as garbage.
    case MeshFormat::Ply:
      return "ply";
    case MeshFormat::Obj:
      return "obj";
  }
  return "";
}

}  // namespace

MeshFormat mesh_format_for_path(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".glb") return MeshFormat::Glb;
  if (ext == ".gltf") return MeshFormat::Gltf;
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".obj") return MeshFormat::Obj;
  throw Error(path.string(), "unknown mesh format '" + ext + "' (use .glb, .gltf, .ply or .obj)");
}

std::string_view mesh_format_name(MeshFormat format) {
  switch (format) {
    case MeshFormat::Glb:
      return "glb";
    case MeshFormat::Gltf:
      return "gltf";
    // ASCII: assimp 5.2.5's binary PLY writer declares uchar colours but writes floats, which
    // MeshLab (and assimp itself) then read as garbage.
    case MeshFormat::Ply:
      return "ply";
    case MeshFormat::Obj:
      return "obj";
  }
  return "?";
}

MeshExportResult export_mesh(const fs::path& path, const VoxelMesh& mesh,
                             const std::vector<MeshPolyline>& trajectories,
                             const MeshExportOptions& options) {
  MeshFormat format = mesh_format_for_path(path);
  if (path.filename().empty() || path.stem().empty())
    throw Error(path.string(), "needs a file name");
  if (!(options.tube_radius > 0) || options.tube_sides < 3 || options.tube_sides > 256)
    throw Error(path.string(), "tube radius must be > 0 and tube sides in 3..256");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(path.string(), "is a folder, expected a file name");

  // Step 1: the parts: one per class present, then the ego vehicle and the trajectories.
  std::vector<Part> parts = voxel_parts(mesh, options.palette);
  if (options.ego_vehicle) {
    // The ST-P3 ego footprint (4.084 x 1.85 m, centre 0.5 m ahead of the origin), 1.6 m tall.
    Part ego;
    ego.name = ego.material = "ego_vehicle";
    ego.color = {235, 235, 240};
    ego.roughness = 0.4f;
    float z0 = options.ego_ground_z;
    ego.mesh = detail::box_mesh({0.5f - 2.042f, -0.925f, z0}, {0.5f + 2.042f, 0.925f, z0 + 1.6f});
    parts.push_back(std::move(ego));
  }
  // PLY has no line elements MeshLab shows, so trajectories there are always tubes.
  bool polylines =
      options.trajectory_style == MeshTrajectoryStyle::Polyline && format != MeshFormat::Ply;
  for (size_t i = 0; i < trajectories.size(); ++i) {
    const MeshPolyline& tr = trajectories[i];
    Part part;
    part.name = tr.name.empty() ? "trajectory_" + std::to_string(i) : tr.name;
    part.material = part.name;
    part.color = tr.color;
    part.roughness = 0.5f;
    part.mesh = polylines ? detail::polyline_mesh(tr.points)
                          : detail::tube_mesh(tr.points, options.tube_radius, options.tube_sides);
    if (!part.mesh.indices.empty()) parts.push_back(std::move(part));
  }
  if (parts.empty())
    throw Error(path.string(), "nothing to export: the grid is empty and no trajectory was given");

  MeshExportResult result;
  for (const Part& p : parts) {
    result.vertices += p.mesh.positions.size();
    if (p.mesh.lines)
      result.line_segments += p.mesh.indices.size() / 2;
    else
      result.triangles += p.mesh.indices.size() / 3;
  }
  result.meshes = result.materials = int(parts.size());

  // Step 2: export into memory. assimp names sidecars after the path it is given, so it gets the
  // real destination; nothing touches the disk until every file is complete.
  std::unique_ptr<aiScene> scene = make_scene(parts, format);
  Assimp::Exporter exporter;
  auto* io = new detail::MemoryIOSystem();  // the exporter owns it
  exporter.SetIOHandler(io);
  std::string target = path.string();
  if (exporter.Export(scene.get(), assimp_format_id(format), target, 0) != AI_SUCCESS)
    throw Error(target, std::string("assimp export failed: ") + exporter.GetErrorString());
  auto main_file = io->files().find(target);
  if (main_file == io->files().end() || main_file->second.empty())
    throw Error(target, "assimp wrote no data");

  // Step 3: commit atomically, sidecars first so that the main file never refers to a missing one.
  std::vector<std::pair<fs::path, const std::string*>> outputs;
  for (const auto& [name, bytes] : io->files())
    if (name != target) outputs.emplace_back(fs::path(name), &bytes);
  outputs.emplace_back(path, &main_file->second);
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (const auto& [file, bytes] : outputs) {
    files.push_back(std::make_unique<AtomicFile>(file));
    try {
      write_file_atomic(files.back()->temp_path(), bytes->data(), bytes->size());
    } catch (const Error& e) {
      throw Error(file.string(), e.problem());  // the user's file, not our temporary
    }
  }
  for (auto& f : files) f->commit();
  result.files.push_back(path);
  for (size_t i = 0; i + 1 < outputs.size(); ++i) result.files.push_back(outputs[i].first);
  return result;
}

}  // namespace occ
