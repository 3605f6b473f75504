#include "render/gl/gl_geometry.h"

#include <cmath>

#include "render/renderer.h"

namespace occ::gl {
namespace {

constexpr uint32_t kNoMaterial = 255;

GlVertex make_vertex(const Eigen::Vector3f& p, const Eigen::Vector3f& n, const Eigen::Vector3f& c,
                     uint32_t material, uint32_t pixel_class, uint32_t flags = 0) {
  return GlVertex{{p.x(), p.y(), p.z()},
                  {n.x(), n.y(), n.z()},
                  {c.x(), c.y(), c.z()},
                  (material & 0xFFu) | ((pixel_class & 0xFFu) << 8) | flags};
}

// Face direction 0..5 (+x, -x, +y, -y, +z, -z), or 6 for a normal off the axes.
int axis_direction(const Eigen::Vector3f& n) {
  for (int a = 0; a < 3; ++a)
    if (std::abs(n[a]) > 0.999f) return 2 * a + (n[a] < 0.0f ? 1 : 0);
  return 6;
}

void append_voxels(const VoxelMesh& mesh, const MaterialTable& materials, GlMeshData& out) {
  const uint32_t base = uint32_t(out.vertices.size());
  out.vertices.resize(base + mesh.vertex_count());
  // Group key per triangle: direction * 4 + stripes * 2 + edges.
  constexpr int kKeys = 7 * 4;
  std::vector<uint8_t> keys(mesh.triangle_count());
  uint32_t counts[kKeys] = {};
  // Quads own their four vertices, so each vertex takes the label of any triangle using it.
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint8_t label = mesh.triangle_class[t];
    const Material& material = materials[label % kNumDisplayLabels];
    const bool stripes = material.pattern == SurfacePattern::Stripes;
    // Edge lines on voxel classes and diff categories, as the ray tracer draws them.
    const bool edges = material.pixel_class < kNumSemanticClasses + 4;
    const uint32_t flags = (stripes ? kLabelStripes : 0u) | (edges ? kLabelEdges : 0u);
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = mesh.indices[3 * t + c];
      out.vertices[base + v] = make_vertex(mesh.positions[v], mesh.normals[v], material.albedo,
                                           label, material.pixel_class, flags);
    }
    const int key =
        axis_direction(mesh.normals[mesh.indices[3 * t]]) * 4 + (stripes ? 2 : 0) + (edges ? 1 : 0);
    keys[t] = uint8_t(key);
    ++counts[key];
  }
  // Counting sort of the triangles by key: one contiguous index range per group.
  const uint32_t first = uint32_t(out.indices.size());
  uint32_t cursor[kKeys];
  uint32_t next = first;
  for (int k = 0; k < kKeys; ++k) {
    cursor[k] = next;
    if (counts[k] > 0) {
      FaceGroup group;
      group.first = next;
      group.count = 3 * counts[k];
      const int direction = k / 4;
      group.axis_aligned = direction < 6;
      if (group.axis_aligned) group.normal[direction / 2] = direction % 2 == 0 ? 1.0f : -1.0f;
      group.stripes = (k & 2) != 0;
      group.edges = (k & 1) != 0;
      out.voxel_groups.push_back(group);
    }
    next += 3 * counts[k];
  }
  out.indices.resize(next);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    uint32_t& at = cursor[keys[t]];
    for (int c = 0; c < 3; ++c) out.indices[at + c] = base + mesh.indices[3 * t + c];
    at += 3;
  }
}

// Meshes with per-triangle colours are expanded to unshared vertices (they are small: the car
// and the tubes), so the colour can travel per vertex.
void append_triangles(const TriangleMesh& mesh, const Eigen::Vector3f& fallback_color,
                      uint32_t pixel_class, GlMeshData& out) {
  const bool per_triangle = mesh.colors.size() == mesh.triangle_count();
  if (!per_triangle) {
    const uint32_t base = uint32_t(out.vertices.size());
    for (size_t v = 0; v < mesh.positions.size(); ++v)
      out.vertices.push_back(make_vertex(mesh.positions[v], mesh.normals[v], fallback_color,
                                         kNoMaterial, pixel_class));
    for (uint32_t i : mesh.indices) out.indices.push_back(base + i);
    return;
  }
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = mesh.indices[3 * t + c];
      out.indices.push_back(uint32_t(out.vertices.size()));
      out.vertices.push_back(make_vertex(mesh.positions[v], mesh.normals[v], mesh.colors[t],
                                         kNoMaterial, pixel_class));
    }
}

}  // namespace

GlMeshData scene_mesh_data(const SceneGeometry& geometry) {
  GlMeshData out;
  append_voxels(geometry.voxels, geometry.materials, out);
  out.voxel_indices = uint32_t(out.indices.size());
  if (!geometry.ego.positions.empty())
    append_triangles(geometry.ego, geometry.ego_color, kPixelEgo, out);
  for (const TrajectoryGeometry& trajectory : geometry.trajectories)
    append_triangles(triangulate_trajectory(trajectory), trajectory.color, kPixelTrajectory, out);
  for (const GlVertex& v : out.vertices)
    out.bounds.extend(Eigen::Vector3f(v.position[0], v.position[1], v.position[2]));
  out.caster_indices = uint32_t(out.indices.size());
  return out;
}

void append_ground(GlMeshData& data, float floor_z, const Eigen::Vector2f& centre, float half_size,
                   const Eigen::Vector3f& albedo) {
  const uint32_t base = uint32_t(data.vertices.size());
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  for (int c = 0; c < 4; ++c) {
    const float sx = (c == 1 || c == 2) ? 1.0f : -1.0f, sy = c >= 2 ? 1.0f : -1.0f;
    const Eigen::Vector3f p(centre.x() + sx * half_size, centre.y() + sy * half_size, floor_z);
    data.vertices.push_back(make_vertex(p, up, albedo, kNoMaterial, kPixelGround));
  }
  // Counter-clockwise seen from above.
  data.indices.insert(data.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

GpuMesh::GpuMesh(const GlFunctions& gl)
    : gl_(&gl),
      vertices_(make_buffer(gl)),
      indices_(make_buffer(gl)),
      vertex_array_(make_vertex_array(gl)) {
  const GLuint vao = vertex_array_.id();
  gl.VertexArrayVertexBuffer(vao, 0, vertices_.id(), 0, sizeof(GlVertex));
  gl.VertexArrayElementBuffer(vao, indices_.id());
  for (GLuint a = 0; a < 4; ++a) {
    gl.EnableVertexArrayAttrib(vao, a);
    gl.VertexArrayAttribBinding(vao, a, 0);
  }
  gl.VertexArrayAttribFormat(vao, 0, 3, GL_FLOAT, GL_FALSE, offsetof(GlVertex, position));
  gl.VertexArrayAttribFormat(vao, 1, 3, GL_FLOAT, GL_FALSE, offsetof(GlVertex, normal));
  gl.VertexArrayAttribFormat(vao, 2, 3, GL_FLOAT, GL_FALSE, offsetof(GlVertex, albedo));
  gl.VertexArrayAttribIFormat(vao, 3, 1, GL_UNSIGNED_INT, offsetof(GlVertex, label));
}

void GpuMesh::upload(const GlMeshData& data) {
  // Orphaning with glNamedBufferData lets llvmpipe skip waiting for the previous frame's draws.
  gl_->NamedBufferData(vertices_.id(), GLsizeiptr(data.vertices.size() * sizeof(GlVertex)),
                       data.vertices.data(), GL_STREAM_DRAW);
  gl_->NamedBufferData(indices_.id(), GLsizeiptr(data.indices.size() * sizeof(uint32_t)),
                       data.indices.data(), GL_STREAM_DRAW);
  index_count_ = GLsizei(data.indices.size());
}

void GpuMesh::draw(uint32_t first, uint32_t count) const {
  if (count == 0) return;
  gl_->BindVertexArray(vertex_array_.id());
  gl_->DrawElements(GL_TRIANGLES, GLsizei(count), GL_UNSIGNED_INT,
                    reinterpret_cast<const void*>(uintptr_t(first) * sizeof(uint32_t)));
}

}  // namespace occ::gl
