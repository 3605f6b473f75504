// What a renderer draws: one grid (or a forecast diffed against its ground truth), how to colour
// it, the ego vehicle, trajectories, light, quality and background. Backend independent: the
// Embree and GL renderers read the same RenderScene and draw it the same way.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scenes/classes.h"
#include "scenes/grid.h"

namespace occ {

// Voxels outside the grid's mask_camera (ignored when the grid has no camera mask).
enum class MaskMode { Show, Dim, Hide };
std::string_view mask_mode_name(MaskMode m);  // "show", "dim", "hide"
std::optional<MaskMode> parse_mask_mode(std::string_view name);

// Diff rendering (when RenderScene::truth is set): All draws correct voxels in class colour plus
// the errors; ErrorsOnly draws only wrong-class, false-positive and false-negative voxels.
enum class DiffMode { All, ErrorsOnly };
std::string_view diff_mode_name(DiffMode m);  // "all", "errors"
std::optional<DiffMode> parse_diff_mode(std::string_view name);

enum class TrajectoryStyle { Solid, Dashed };

struct TrajectoryOverlay {
  // Waypoints in the grid (ego) frame, metres. Drawn as a tube from `start` (normally the ego
  // at the origin) through the points, at `height` above the ground under the ego.
  std::vector<Eigen::Vector2f> points;
  Eigen::Vector2f start = Eigen::Vector2f::Zero();
  Rgb color{230, 25, 75};
  TrajectoryStyle style = TrajectoryStyle::Solid;
  std::string label;     // legend text ("ground truth", "OccLLaMA"); drawn by the figure layer
  float radius = 0.18f;  // tube radius, metres
  float height = 0.35f;  // metres above the ego ground
  bool markers = true;   // a sphere at each waypoint
};

struct EgoVehicle {
  bool visible = true;
  // Empty: the built-in low-poly car. Otherwise any model file assimp reads (OBJ, PLY, glTF,
  // STL, ...), scaled to `size` and placed like the built-in car; unreadable -> occ::Error.
  std::string model_path;
  Eigen::Vector3f size{4.08f, 1.85f, 1.6f};            // length (x), width (y), height (z), metres
  Eigen::Vector2f position = Eigen::Vector2f::Zero();  // centre on the ground, ego frame
  float yaw_rad = 0.0f;
  // Ground height under the ego; NaN = detect from the grid (top of the flat classes near the
  // ego column, falling back to z = 0).
  float ground_z = std::numeric_limits<float>::quiet_NaN();
  Rgb color{235, 235, 240};
};

struct LightOptions {
  float sun_azimuth_deg = 135.0f;  // from +x towards +y (135 = from behind-left of the ego)
  float sun_elevation_deg = 50.0f;
  float sun_intensity = 1.0f;       // direct light scale
  float ambient_intensity = 0.45f;  // sky light scale
  bool shadows = true;              // ray-traced (Embree) / shadow-mapped (GL) sun shadows
};

struct QualityOptions {
  int supersample = 1;             // per-axis AA factor: 1 (off), 2 (4 samples), 3, 4
  bool ambient_occlusion = false;  // the quality option: soft contact shadows
  int ao_samples = 8;              // AO rays per sample
  float ao_radius = 1.6f;          // metres
  bool fast_bev = true;            // top-down ortho cameras use the exact per-column path
  bool voxel_edges = true;         // faint lines on voxel boundaries (fade with distance)
  bool soft_shadows = true;        // with supersampling: each sample sees a jittered sun disk
};

enum class BackgroundKind { Sky, Solid, Transparent };

struct BackgroundOptions {
  BackgroundKind kind = BackgroundKind::Sky;
  Rgb color{255, 255, 255};  // Solid
  bool ground_plane = true;  // an infinite plane under the grid (z = grid origin)
  Rgb ground_color{196, 196, 190};
};

// Which buffers the caller needs; skipping depth/class-id saves a pass in the GL backend.
struct OutputOptions {
  bool depth = true;
  bool class_id = true;
};

struct RenderScene {
  OccupancyGrid grid;                  // the forecast (or the only grid)
  std::optional<OccupancyGrid> truth;  // diff mode when set: must share grid.spec
  DiffMode diff_mode = DiffMode::All;
  Palette palette = Palette::OccWorld;
  MaskMode mask_mode = MaskMode::Show;
  EgoVehicle ego;
  std::vector<TrajectoryOverlay> trajectories;
  LightOptions light;
  QualityOptions quality;
  BackgroundOptions background;
  OutputOptions outputs;

  // Throws occ::Error("render scene", ...) for an invalid grid, a truth grid of another spec,
  // supersample outside 1..4, ao_samples outside 1..64, non-finite light or trajectory values.
  void validate() const;
};

}  // namespace occ
