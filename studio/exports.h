// The studio's exports of what a connection shows: a PNG of the viewports, the paper figure sheet
// (PDF or SVG), an MP4 of the scene with the current layout and camera, and a glTF (GLB) of the
// frame. Each is planned as the library job of the matching command (views/frame_render.h,
// figure_job.h, video.h, frame_mesh.h), so it has an `occ render/figure/video/export-mesh`
// command line that writes the same file, and runs on one background thread with progress while
// the UI stays live.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "studio/ticket_worker.h"
#include "studio/view_state.h"
#include "views/figure_job.h"
#include "views/frame_mesh.h"
#include "views/frame_render.h"
#include "views/video.h"

namespace occ::studio {

class StudioData;

enum class ExportKind { Png, FigurePdf, FigureSvg, Video, Gltf };

// The export folder: `dir` created if needed, or a new occ-studio-XXXXXX folder in the temp dir
// when `dir` is empty. Throws occ::Error naming the folder when it cannot be made.
std::filesystem::path make_export_dir(const std::filesystem::path& dir);
const char* export_label(ExportKind kind);  // "PNG", "Figure PDF", ...

// Why `kind` cannot be exported from this view ("" when it can): figures and videos need a
// dataset scene with forecasts (figures), a single labels.npz only has PNG and glTF.
std::string export_unavailable(ExportKind kind, const ViewState& state, const StudioData& data);

struct ExportJob {
  ExportKind kind = ExportKind::Png;
  std::filesystem::path output;
  // Png: the truth panel is exactly `occ render` of this job; the forecast and diff panels
  // (views/panel.h scenes, as the viewports show them) are rendered with its camera and put
  // beside it, 4 white pixels apart.
  views::FrameRenderJob render;
  std::vector<std::optional<RenderScene>> other_panels;  // nullopt: no forecast (a grey panel)
  views::FigureJob figure;                               // FigurePdf, FigureSvg
  views::VideoJob video;                                 // Video
  views::FrameMeshJob mesh;                              // Gltf
  // The `occ` arguments that write the same file (for Png: its truth panel), -o included.
  std::vector<std::string> command() const;
};

// Plans an export of the view: `panel_width` x `panel_height` is one viewport's size in device
// pixels (the PNG's panels), `gl` the GL context kind the render thread uses. Throws occ::Error
// when the view cannot be exported as `kind` (export_unavailable).
ExportJob plan_export(ExportKind kind, const ViewState& state, StudioData& data, int panel_width,
                      int panel_height, GlContextKind gl, const std::filesystem::path& output);

// Runs a job on the calling thread: progress in 0..1, cancel checked between frames and panels.
// `renderer` is a GL renderer kept between PNG exports (made on first use). Throws occ::Error.
void run_export(const ExportJob& job, const std::function<void(double)>& progress,
                const std::atomic<bool>* cancel, std::unique_ptr<Renderer>& renderer);

// One export in flight: the render thread reads its progress, the worker fills it in.
struct ExportTicket {
  ExportJob job;
  std::string name;                 // the file name (and the download's)
  std::atomic<double> progress{0};  // 0..1
  std::atomic<bool> finished{false};
  std::atomic<bool> changed{true};  // progress or state moved since the UI last looked
  std::string error;                // set before `finished` when it failed
};

// The background exporter: one worker thread, jobs in order; wake() after each progress step
// (every 2%) and at the end, so the render thread redraws the progress bar.
class ExportWorker {
 public:
  explicit ExportWorker(std::function<void()> wake);
  // Destroying it cancels the running job, drops the queued ones and joins (TicketWorker).

  std::shared_ptr<ExportTicket> submit(ExportJob job, std::string name);

 private:
  void handle(ExportTicket& t, const std::atomic<bool>& cancel);

  std::function<void()> wake_;
  std::unique_ptr<Renderer> renderer_;  // the worker thread's GL context, made on the first PNG
  TicketWorker<ExportTicket> worker_;   // last: its thread uses the members above
};

}  // namespace occ::studio
