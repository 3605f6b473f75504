// The backend-independent half of rendering, shared by the Embree and GL backends so that both
// draw the same thing: which label each voxel shows (diff and mask modes), the materials of
// those labels, the voxel mesh, the ego vehicle mesh and the trajectory tubes and markers.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "render/render_scene.h"
#include "render/renderer.h"
#include "scenes/voxel_mesh.h"

namespace occ {

// Display labels (VoxelMesh::triangle_class values): classes 0..16, the diff categories
// kPixelWrongClass/FalsePositive/FalseNegative (18..20), and any of them | kLabelDimmed for
// voxels outside the camera mask in MaskMode::Dim. kLabelEmpty marks voxels not drawn.
constexpr uint8_t kLabelDimmed = 32;
constexpr uint8_t kLabelEmpty = 255;
constexpr int kNumDisplayLabels = 64;

// Per-voxel display labels of a scene (spec.count() entries, kLabelEmpty where nothing is drawn).
std::vector<uint8_t> display_labels(const RenderScene& scene);

enum class SurfacePattern : uint8_t {
  Plain,
  Stripes,  // diagonal stripes of `albedo` and `albedo2` (world-space, 0.35 m period)
};

struct Material {
  Eigen::Vector3f albedo{0.8f, 0.8f, 0.8f};  // linear RGB
  Eigen::Vector3f albedo2{1.0f, 1.0f, 1.0f};
  SurfacePattern pattern = SurfacePattern::Plain;
  uint8_t pixel_class = 0;  // the class_id buffer value for this label (dimmed -> its class)
};
using MaterialTable = std::array<Material, kNumDisplayLabels>;
MaterialTable make_materials(const RenderScene& scene);

// Colour-blind-safe (Okabe-Ito) diff colours, sRGB; also used by legends.
Rgb diff_color(uint8_t diff_label);

// A plain indexed triangle mesh (ego vehicle, tubes for GL).
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // per vertex
  std::vector<uint32_t> indices;
  std::vector<Eigen::Vector3f> colors;  // per triangle, linear RGB; empty = one colour
  void append(const TriangleMesh& other);
  size_t triangle_count() const { return indices.size() / 3; }
};

// The built-in low-poly car: +x forward, +z up, bottom at z = 0, centred on x/y, fitted to size.
TriangleMesh builtin_car_mesh(const Eigen::Vector3f& size);
// Any assimp-readable model, scaled uniformly to fit `size` (+x forward, +z up assumed), bottom
// at z = 0, centred on x/y. Throws occ::Error naming the file when it cannot be read or is empty.
TriangleMesh load_vehicle_model(const std::string& path, const Eigen::Vector3f& size);

// One trajectory as round tube segments (dashes are separate segments) and sphere markers.
struct TrajectoryGeometry {
  std::vector<std::array<Eigen::Vector3f, 2>> segments;
  std::vector<Eigen::Vector3f> markers;
  float radius = 0.18f;
  float marker_radius = 0.36f;
  Eigen::Vector3f color{1, 0, 0};  // linear RGB
};
// Tubes (capped cylinders) and low-poly spheres as triangles, for rasterisers.
TriangleMesh triangulate_trajectory(const TrajectoryGeometry& trajectory, int sides = 12);

struct SceneGeometry {
  VoxelMesh voxels;  // triangle_class = display labels
  MaterialTable materials;
  TriangleMesh ego;  // in the grid frame, placed on the ground; empty when hidden
  Eigen::Vector3f ego_color{0.8f, 0.8f, 0.8f};  // linear
  std::vector<TrajectoryGeometry> trajectories;
  float ground_z = 0.0f;  // ground height under the ego (trajectories, ego)
  float floor_z = -1.0f;  // the background ground plane (grid bottom)
};

// Validates the scene, then builds everything a backend draws. Throws occ::Error.
// `voxel_mesh` = false skips the mesh (the BEV path reads the labels directly).
SceneGeometry build_scene_geometry(const RenderScene& scene, bool voxel_mesh = true);

// What prepare_scene() (render/renderer.h) returns: the scene and its geometry, built for
// `voxel_mesh` (false when the camera takes the exact BEV path, which reads labels directly).
struct PreparedScene {
  RenderScene scene;
  SceneGeometry geometry;
  bool voxel_mesh = true;
};

// Ground height near the ego: top of the flat classes (11..14) in the columns around the
// origin, or the grid's bottom (origin z) when there are none.
float estimate_ego_ground(const OccupancyGrid& grid);

}  // namespace occ
