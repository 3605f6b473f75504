// Cameras for the voxel renderers: perspective or orthographic, built from eye/target/up, with
// the named presets papers use. All positions are in the grid's (ego) frame: x forward, y left,
// z up, metres. Grids are ego-centred, so presets follow the ego automatically.
//
// Pixel convention shared by every backend: pixel (x, y) has x to the right and y down from the
// top-left corner; its centre is at (x + 0.5, y + 0.5). Matrices follow OpenGL: view maps world
// to camera space (camera looks down -z), projection maps to clip space with NDC in [-1, 1]^3.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scenes/grid.h"

namespace occ {

enum class ProjectionKind { Perspective, Orthographic };

struct Camera {
  Eigen::Vector3f eye{-12.0f, 0.0f, 7.0f};
  Eigen::Vector3f target{10.0f, 0.0f, 0.0f};
  Eigen::Vector3f up{0.0f, 0.0f, 1.0f};
  ProjectionKind projection = ProjectionKind::Perspective;
  float fov_y_deg = 55.0f;     // perspective: vertical field of view
  float ortho_height = 80.0f;  // orthographic: metres covered by the image height
  int width = 1920, height = 1080;
  float near_clip = 0.1f, far_clip = 1000.0f;

  // Throws occ::Error("camera", ...) naming the bad parameter: non-finite values, eye == target,
  // up parallel to the view direction, fov outside (0, 180), ortho_height <= 0, width/height
  // outside 1..16384, near_clip <= 0 or far_clip <= near_clip.
  void validate() const;

  float aspect() const { return float(width) / float(height); }
  // Unit vectors of the camera frame in world space.
  Eigen::Vector3f forward() const;  // eye -> target
  Eigen::Vector3f right() const;
  Eigen::Vector3f true_up() const;  // orthogonalised up

  Eigen::Matrix4f view_matrix() const;        // world -> camera (camera looks down -z)
  Eigen::Matrix4f projection_matrix() const;  // camera -> clip (OpenGL NDC)
  Eigen::Matrix4f view_projection() const { return projection_matrix() * view_matrix(); }

  // Continuous pixel coordinates (see the convention above) of a world point, and its view
  // depth (metres along forward()); nullopt when behind the camera.
  struct Projected {
    Eigen::Vector2f pixel;
    float depth;
  };
  std::optional<Projected> project(const Eigen::Vector3f& world) const;

  // The primary ray through continuous pixel coordinates (px, py): origin and unit direction.
  // Perspective rays start at the eye; orthographic rays start on the image plane through eye.
  void ray(float px, float py, Eigen::Vector3f& origin, Eigen::Vector3f& direction) const;
};

// Options for the presets (0 or NaN leaves the preset's own choice).
struct PresetOptions {
  float yaw_deg = 0.0f;     // orbit: azimuth about the ego, 0 = from behind, 90 = from the left
  float pitch_deg = 30.0f;  // orbit: elevation above the horizon
  float distance = 0.0f;    // orbit/chase: metres from the ego (0 = preset default)
  float fov_y_deg = 0.0f;   // perspective presets: override the vertical fov
  float ego_height = 0.0f;  // z of the ground under the ego (front/chase eye heights add to it)
};

// "bev"      top-down orthographic over the whole grid, x (forward) up in the image, y (left) left.
// "chase"    behind and above the ego, looking ahead.
// "front"    driver's eye view, looking forward.
// "orbit"    around the ego at yaw/pitch/distance.
// "overview" oblique from behind and above, the whole grid in view (OccWorld figure style).
// Throws occ::Error("camera", ...) for an unknown name or bad size/options.
Camera camera_preset(std::string_view name, const GridSpec& spec, int width, int height,
                     const PresetOptions& options = {});
const std::vector<std::string>& camera_preset_names();

// A perspective camera from explicit parameters; validated.
Camera custom_camera(const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                     const Eigen::Vector3f& up, float fov_y_deg, int width, int height);

// True when the camera looks straight down orthographically with x up in the image, the case
// the exact per-column BEV path handles.
bool is_top_down(const Camera& camera);

}  // namespace occ
