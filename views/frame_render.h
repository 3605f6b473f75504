// `occ render` as a function: one frame (or a forecast diffed against its ground truth) with its
// ego paths, rendered with the given look and camera. The command parses its options into a
// FrameRenderJob; the studio's PNG export builds the same job from what it shows, so both give
// the same pixels.
#pragma once

#include <string>
#include <vector>

#include "render/renderer.h"
#include "views/camera_choice.h"

namespace occ::views {

enum class TrajectoryMode { Auto, Required, None };  // --trajectory auto | gt | none

struct FrameRenderJob {
  std::string frame;  // a frame reference (views/frame_ref.h)
  std::string diff;   // the truth to diff against (same forms); empty = no diff
  DiffMode diff_mode = DiffMode::All;
  TrajectoryMode trajectory = TrajectoryMode::Auto;
  std::string plan;       // a forecast.npz whose predicted path is drawn; empty = none
  std::vector<int> hide;  // classes drawn as free space (--hide), in every grid
  // Palette, mask mode, light, quality, background and ego of the render (grid, truth and
  // trajectories are filled in from the references).
  RenderScene look;
  CameraChoice camera;
  int width = 1920, height = 1080;
  Backend backend = Backend::Embree;
  GlContextKind gl_context = GlContextKind::Auto;
};

struct FrameRenderResult {
  RenderOutput output;
  Camera camera;
  std::string renderer;  // the renderer's description
};

// Renders a job; `renderer` may be given (its backend must be job.backend), else one is made.
FrameRenderResult render_frame(const FrameRenderJob& job, Renderer* renderer = nullptr);

// The job's `occ render` options (everything after "render"), without -o.
std::vector<std::string> render_arguments(const FrameRenderJob& job);

}  // namespace occ::views
