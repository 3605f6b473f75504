// The camera of a view, as every command and the studio name it: a preset (render/camera.h) with
// its orbit options, or a custom pose (eye, target, up, fov; orthographic with --ortho; clip
// planes with --clip). The studio's camera, however it was orbited, is one of these, so each
// studio export has an `occ render/video` command line that gives the same picture.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "render/camera.h"
#include "scenes/grid.h"

namespace occ::views {

struct CameraChoice {
  std::string view = "chase";  // a preset name, or "custom"
  PresetOptions preset;        // presets: yaw/pitch/distance/fov (ego_height is set per frame)
  // custom:
  Eigen::Vector3f eye{0, 0, 0}, target{0, 0, 0}, up{0, 0, 1};
  float fov_y_deg = 55.0f;
  std::optional<float> ortho_height;            // orthographic, metres of image height
  std::optional<std::pair<float, float>> clip;  // near, far (default: Camera's)
};

// The camera for an image of width x height over `spec`, the ground under the ego at
// `ego_height`. Throws occ::Error for an unknown preset or a degenerate custom pose.
Camera choose_camera(const CameraChoice& choice, const GridSpec& spec, int width, int height,
                     float ego_height = 0.0f);

// The custom choice that reproduces `camera` exactly (any projection, clip planes included).
CameraChoice custom_choice(const Camera& camera);

// The command-line options of a choice (--view NAME [--yaw ...], or --view custom --eye ...),
// with floats written so that they parse back to the same values.
std::vector<std::string> camera_arguments(const CameraChoice& choice);

}  // namespace occ::views
