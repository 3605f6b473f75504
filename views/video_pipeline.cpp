#include "views/video_pipeline.h"

#include <chrono>
#include <future>

#include "scenes/error.h"
#include "views/serial_worker.h"

namespace occ::views {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

PipelineTimes run_video_pipeline(const PipelineRun& run, Renderer& renderer, const Camera& camera,
                                 VideoCompositor& compositor, VideoWriter& writer) {
  PipelineTimes times;
  std::vector<ImageRGBA> rendered[2] = {std::vector<ImageRGBA>(run.panels),
                                        std::vector<ImageRGBA>(run.panels)};
  int current = 0;
  struct FinishTimes {
    double compose_ms = 0, encode_ms = 0;
  };
  // Declared after the buffers its tasks read, so that an exception waits for them first.
  SerialWorker finisher;               // composes and encodes, one frame behind the renderer
  std::future<FinishTimes> finishing;  // compose + add_frame of the previous frame
  SerialWorker preparer;               // prepares, one frame ahead of the renderer
  if (run.frames == 0) return times;
  std::future<PreparedFrame> next = preparer.submit([&run] { return run.prepare(0); });

  for (size_t i = 0; i < run.frames; ++i) {
    if (run.cancel && run.cancel->load())
      throw Error(run.cancel_where, "interrupted; no video written");
    PreparedFrame frame = next.get();  // rethrows a read error (naming the file)
    times.load_ms += frame.load_ms;
    if (i + 1 < run.frames) next = preparer.submit([&run, i] { return run.prepare(i + 1); });
    std::vector<const ImageRGBA*> images(run.panels, nullptr);

    // The panels render one after another. Rendering them at the same time on one GL context
    // each (one thread each) measured ~4 % more frames/s but crashed once in llvmpipe/OSMesa in
    // ~10 runs of the video tests, so it is not done.
    const auto t_render = Clock::now();
    for (auto& [p, prepared] : frame.to_render)
      rendered[current][p] = renderer.render(*prepared, camera).color;
    times.render_ms += ms_since(t_render);
    for (auto& [p, prepared] : frame.to_render) images[p] = &rendered[current][p];

    if (finishing.valid()) {
      const FinishTimes t = finishing.get();  // rethrows a write error
      times.compose_ms += t.compose_ms;
      times.encode_ms += t.encode_ms;
      if (run.progress) run.progress(int64_t(i), int64_t(run.frames));
    }
    finishing =
        finisher.submit([&compositor, &writer, images = std::move(images),
                         overlays = std::move(frame.overlays), fo = std::move(frame.frame)] {
          FinishTimes t;
          const auto t_compose = Clock::now();
          const FrameBgra frame_image = compositor.compose(images, overlays, fo);
          t.compose_ms = ms_since(t_compose);
          const auto t_encode = Clock::now();
          writer.add_frame(frame_image);
          t.encode_ms = ms_since(t_encode);
          return t;
        });
    current ^= 1;
  }
  const FinishTimes t = finishing.get();
  times.compose_ms += t.compose_ms;
  times.encode_ms += t.encode_ms;
  if (run.progress) run.progress(int64_t(run.frames), int64_t(run.frames));
  return times;
}

}  // namespace occ::views
