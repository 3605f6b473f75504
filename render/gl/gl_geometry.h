// A SceneGeometry (render/scene_geometry.h) as one interleaved vertex buffer: the voxel mesh,
// the ego vehicle and the trajectory tubes, each vertex tagged with its material and pixel class.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "render/gl/gl_objects.h"
#include "render/scene_geometry.h"

namespace occ::gl {

struct GlVertex {
  float position[3];
  float normal[3];
  float albedo[3];  // linear RGB
  uint32_t label;   // see the kLabel* bits
};
static_assert(sizeof(GlVertex) == 40, "GlVertex layout is shared with lit_vs.glsl");

// GlVertex::label: bits 0-7 material index (display label), 8-15 pixel class (class_id value),
// and flags for the lit shader.
constexpr uint32_t kLabelStripes = 1u << 16;  // SurfacePattern::Stripes (albedo2 by material)
constexpr uint32_t kLabelEdges = 1u << 17;    // voxel faces: draw voxel edge lines

// A run of voxel triangles drawn with one program: same face direction (so one draw knows
// whether the sun can reach it) and the same pattern flags.
struct FaceGroup {
  uint32_t first = 0, count = 0;  // index range
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  bool axis_aligned = true;  // false: a leftover of faces that are not (drawn as curved meshes)
  bool stripes = false, edges = false;
};

struct GlMeshData {
  std::vector<GlVertex> vertices;
  std::vector<uint32_t> indices;
  Eigen::AlignedBox3f bounds;           // of every vertex (empty box when there are none)
  uint32_t voxel_indices = 0;           // indices [0, voxel_indices): the closed voxel mesh
  std::vector<FaceGroup> voxel_groups;  // partition of [0, voxel_indices)
  uint32_t caster_indices = 0;          // indices [0, caster_indices) cast shadows (not the ground)
};

// Voxels (material = display label), ego (kPixelEgo) and trajectories (kPixelTrajectory).
// Voxel triangles come out sorted into FaceGroups (six directions x stripes x edges).
GlMeshData scene_mesh_data(const SceneGeometry& geometry);

// Appends the ground plane z = floor_z as one quad `half_size` metres around `centre` (drawn
// with depth clamping, so it reaches the horizon like the ray tracer's infinite plane).
void append_ground(GlMeshData& data, float floor_z, const Eigen::Vector2f& centre, float half_size,
                   const Eigen::Vector3f& albedo);

// The mesh on the GPU: one vertex array over an interleaved vertex buffer and an index buffer;
// upload() replaces their contents.
class GpuMesh {
 public:
  explicit GpuMesh(const GlFunctions& gl);
  void upload(const GlMeshData& data);
  // Draws indices [first, first + count) with the bound program.
  void draw(uint32_t first, uint32_t count) const;
  uint32_t index_count() const { return uint32_t(index_count_); }

 private:
  const GlFunctions* gl_;
  Buffer vertices_, indices_;
  VertexArray vertex_array_;
  GLsizei index_count_ = 0;
};

}  // namespace occ::gl
