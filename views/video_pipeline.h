// occ video's frame pipeline, apart from what the frames show: the CPU half of frame n + 1
// (reading, scoring, meshing) runs on one worker thread while the calling thread renders frame n,
// and composing and encoding frame n - 1 run on a second worker (x264 and llvmpipe share the two
// cores). The panels are double-buffered so the compositor reads one set while the renderer
// writes the other; at most one task runs on each worker.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "exports/video_compositor.h"
#include "exports/video_writer.h"
#include "render/camera.h"
#include "render/renderer.h"

namespace occ::views {

// One video frame, prepared: what to render into which panel, and the texts over it.
struct PreparedFrame {
  std::vector<std::pair<size_t, std::shared_ptr<const PreparedScene>>> to_render;  // (panel, scene)
  std::vector<PanelOverlay> overlays;                                              // per panel
  FrameOverlay frame;
  double load_ms = 0;  // reading inputs, for the timing summary
};

struct PipelineTimes {
  double load_ms = 0, render_ms = 0, compose_ms = 0, encode_ms = 0;  // summed over frames
};

struct PipelineRun {
  size_t frames = 0;
  size_t panels = 0;
  // Builds frame i; runs on the preparing worker, one frame ahead, in order. An exception (a
  // read error naming its file) stops the run.
  std::function<PreparedFrame(size_t i)> prepare;
  // Called after each frame is encoded with (done, total); may be empty.
  std::function<void(int64_t done, int64_t total)> progress;
  // Checked before every frame: true stops the run with occ::Error(cancel_where, "interrupted").
  const std::atomic<bool>* cancel = nullptr;
  std::string cancel_where;
};

// Renders every frame with `renderer` and `camera`, composes it and adds it to `writer` (which the
// caller opened and closes). The caller's `prepare` must not touch what the pipeline owns.
PipelineTimes run_video_pipeline(const PipelineRun& run, Renderer& renderer, const Camera& camera,
                                 VideoCompositor& compositor, VideoWriter& writer);

}  // namespace occ::views
