// Options shared by the view commands (occ render, occ video): the camera (a preset with its
// orbit options, or a custom pose) and the image size, parsed the same way everywhere.
#pragma once

#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "views/camera_choice.h"

namespace occ::app {

struct CameraArgs {
  explicit CameraArgs(std::string default_view) : view(std::move(default_view)) {}
  std::string view;
  std::string eye, target, up = "0,0,1", clip;
  float yaw = 0, pitch = 30, distance = 0, fov = 0, ortho = 0;
};

// Adds --view (with its help text), --yaw, --pitch, --distance, --fov, --eye, --target, --up,
// --ortho and --clip to `cmd`.
void add_camera_options(CLI::App* cmd, CameraArgs& args, const std::string& view_help);

// Throws occ::Error naming the option for malformed values or a custom view without its pose.
views::CameraChoice camera_choice(const CameraArgs& args);

// "WIDTHxHEIGHT", each in min_side..16384; throws occ::Error("--size", ...).
std::pair<int, int> parse_size(const std::string& text, int min_side);

}  // namespace occ::app
