// A scene rendered frame by frame into an MP4, a GIF or a PNG folder (`occ video`, the studio's
// video export, bench/video/): ground truth alone, beside a forecast, with the forecast's diff, or
// a grid of forecasters. Built from the view layer's pieces: the step planner (which frame and
// forecast step each video frame shows), the panels (what each shows) and the frame pipeline.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "analysis/occupancy_metrics.h"
#include "exports/video_writer.h"
#include "render/renderer.h"
#include "scenes/classes.h"
#include "views/camera_choice.h"
#include "views/step_planner.h"  // VideoWalk

namespace occ::views {

enum class VideoLayout { Single, SideBySide, Triple, Grid };

struct VideoJob {
  std::filesystem::path data;                    // dataset root
  std::string scene;                             // its name
  std::vector<std::filesystem::path> forecasts;  // forecast folders, one panel each
  std::vector<std::string> labels;               // panel titles; empty = the manifests' methods
  VideoLayout layout = VideoLayout::SideBySide;
  VideoWalk walk = VideoWalk::Rolling;
  int horizon_steps = 2;  // rolling: steps ahead (1..horizon), 2 = 1.0 s
  int anchor = -1;        // anchor: frame index of the last observed frame; -1 = first sample
  int history_steps = 3;  // anchor: observed frames shown before it (3 = t from -1.5 s)
  CameraChoice camera;    // a preset (follows the ego: grids are ego-centred) or a custom pose
  Backend backend = Backend::GL;
  GlContextKind gl_context = GlContextKind::Auto;  // --gl
  int width = 1920, height = 1080;
  double fps = 2;
  std::filesystem::path output;
  Palette palette = Palette::OccWorld;
  MetricConvention convention = MetricConvention::OccWorld;
  VideoOptions video;
  bool shadows = true;
  int supersample = 1;
  bool trajectories = true;
  // Progress: called after each frame with (done, total); empty = silent.
  std::function<void(int64_t done, int64_t total)> progress;
  // Checked before every frame: when it becomes true the run stops with an occ::Error and the
  // partial output is removed (the command sets it from SIGINT/SIGTERM).
  const std::atomic<bool>* cancel = nullptr;
};

struct VideoResult {
  int64_t frames = 0;
  int width = 0, height = 0;
  double seconds = 0;  // wall time of the whole run, loading included
  std::string encoder;
  std::string renderer;  // the renderer's description (backend, GL context)
  // Where the time went, summed over frames (milliseconds).
  double load_ms = 0, render_ms = 0, compose_ms = 0, encode_ms = 0;
};

VideoResult make_video(const VideoJob& job);

// The job's `occ video` options (everything after "video"), progress and cancel left out.
std::vector<std::string> video_arguments(const VideoJob& job);

}  // namespace occ::views
