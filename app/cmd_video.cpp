// occ video: a scene rendered frame by frame into an MP4, a GIF or a PNG folder: ground truth
// alone, beside a forecast, with the forecast's diff, or a grid of forecasters. The command parses
// its options into a views::VideoJob; views/video.h makes the video.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/view_options.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "views/frame_ref.h"
#include "views/panel_text.h"
#include "views/video.h"

namespace occ::app {

using Clock = std::chrono::steady_clock;
using views::VideoJob;
using views::VideoLayout;
using views::VideoResult;
using views::VideoWalk;

namespace {

// Ctrl-C / SIGTERM during `occ video`: stop at the next frame and unwind, so the temporary output
// is removed instead of being left beside the destination. The one process-wide flag a signal
// handler can set.
std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) {
  g_interrupted.store(true);
}

// Installs the handlers for the lifetime of one run and restores the previous ones.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted.store(false);
    old_int_ = std::signal(SIGINT, on_interrupt);
    old_term_ = std::signal(SIGTERM, on_interrupt);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};

struct VideoArgs {
  std::string reference, data, scene, output, layout = "side-by-side";
  CameraArgs camera{"chase"};
  std::string backend = "gl", gl = "auto";
  std::string size = "1920x1080", walk = "rolling", palette = "occworld", metric = "occworld";
  // ultrafast: at crf 20 a 1080p side-by-side video decodes to within 52 dB PSNR of veryfast's
  // (no visible difference on flat-shaded renders) for ~1.8x the file size, and encodes in
  // ~12 ms instead of ~19 ms a frame on the 2-core machine, where encoding shares the cores with
  // rendering (docs/PERFORMANCE.md, "Exports: video").
  std::string preset = "ultrafast";
  std::vector<std::string> forecasts, labels;
  double fps = 2, horizon = 1.0;
  int anchor = -1, history = 3, crf = 20, ssaa = 1;
  bool no_shadows = false, no_trajectories = false, strict_codec = false, quiet = false;
  bool walk_given = false, anchor_given = false;
};

// The scene (and, for the anchor walk, the anchor) from DATASET:SCENE[:FRAME], or from the older
// --data DATASET --scene SCENE [--anchor N].
void choose_scene(const VideoArgs& a, VideoJob& job) {
  if (a.reference.empty()) {
    if (a.data.empty() || a.scene.empty())
      throw Error("occ video", "give the scene as DATASET:SCENE (or --data DATASET --scene SCENE)");
    job.data = a.data;
    job.scene = a.scene;
    return;
  }
  if (!a.scene.empty())
    throw Error(a.reference, "give the scene once: as DATASET:SCENE or as --scene, not both");
  const views::FrameRef ref = views::parse_frame_ref(a.reference, a.data);
  if (ref.dataset.empty() || ref.scene.empty())
    throw Error(a.reference, "occ video needs a scene of a dataset (DATASET:SCENE[:FRAME])");
  job.data = ref.dataset;
  job.scene = ref.scene;
  if (ref.frame.empty()) return;
  // DATASET:SCENE:FRAME: FRAME is the anchor, so the walk is the anchor walk.
  if (a.anchor_given) throw Error(a.reference, "names the anchor frame; drop --anchor");
  if (a.walk_given && a.walk != "anchor")
    throw Error(a.reference, "a frame in the reference is the anchor of --walk anchor");
  job.walk = VideoWalk::Anchor;
  job.anchor = views::resolve_frame_ref(ref, read_dataset(ref.dataset)).frame;
}

void run_video(const VideoArgs& a) {
  VideoJob job;
  for (const auto& f : a.forecasts) job.forecasts.emplace_back(f);
  job.labels = a.labels;
  if (!job.labels.empty() && job.labels.size() != job.forecasts.size())
    throw Error("--label", "give one label per --forecast (" +
                               std::to_string(job.forecasts.size()) + "), got " +
                               std::to_string(job.labels.size()));
  const std::map<std::string, VideoLayout> layouts = {{"single", VideoLayout::Single},
                                                      {"side-by-side", VideoLayout::SideBySide},
                                                      {"triple", VideoLayout::Triple},
                                                      {"grid", VideoLayout::Grid}};
  if (!layouts.count(a.layout))
    throw Error("--layout",
                "expected single, side-by-side, triple or grid, got '" + a.layout + "'");
  job.layout = layouts.at(a.layout);
  if (a.walk != "rolling" && a.walk != "anchor")
    throw Error("--walk", "expected rolling or anchor, got '" + a.walk + "'");
  job.walk = a.walk == "rolling" ? VideoWalk::Rolling : VideoWalk::Anchor;
  const double steps = a.horizon / kStepSeconds;
  if (!(steps >= 1) || std::abs(steps - std::round(steps)) > 1e-6)
    throw Error("--horizon",
                "expected a multiple of 0.5 s (0.5 .. 3.0), got " + views::fixed(a.horizon, 2));
  job.horizon_steps = int(std::lround(steps));
  job.anchor = a.anchor;
  choose_scene(a, job);
  if (a.history < 0) throw Error("--history", "must be >= 0");
  job.history_steps = a.history;
  job.camera = camera_choice(a.camera);
  const auto backend = parse_backend(a.backend);
  if (!backend) throw Error("--backend", "expected gl or embree, got '" + a.backend + "'");
  job.backend = *backend;
  const auto gl = parse_gl_context(a.gl);
  if (!gl) throw Error("--gl", "expected auto, egl or osmesa, got '" + a.gl + "'");
  job.gl_context = *gl;
  std::tie(job.width, job.height) = parse_size(a.size, 16);
  job.fps = a.fps;
  job.output = a.output;
  const auto palette = parse_palette(a.palette);
  if (!palette) throw Error("--palette", "expected occworld or nuscenes, got '" + a.palette + "'");
  job.palette = *palette;
  const auto conv = parse_convention(a.metric);
  if (!conv) throw Error("--metric", "expected occworld or occ3d, got '" + a.metric + "'");
  job.convention = *conv;
  job.video.crf = a.crf;
  job.video.preset = a.preset;
  job.video.allow_fallback = !a.strict_codec;
  job.shadows = !a.no_shadows;
  if (a.ssaa < 1 || a.ssaa > 4) throw Error("--ssaa", "expected 1..4");
  job.supersample = a.ssaa;
  job.trajectories = !a.no_trajectories;

  const bool tty = isatty(fileno(stderr));
  const auto t0 = Clock::now();
  if (!a.quiet)
    job.progress = [tty, t0, last = std::make_shared<int64_t>(-1)](int64_t done, int64_t total) {
      const double el = std::chrono::duration<double>(Clock::now() - t0).count();
      const double fps = el > 0 ? done / el : 0;
      const int64_t decile = done * 10 / total;
      if (!tty && decile == *last && done != total) return;
      *last = decile;
      std::fprintf(stderr, "%socc video: frame %lld/%lld  %.1f fps  ETA %.0f s%s", tty ? "\r" : "",
                   (long long)done, (long long)total, fps, fps > 0 ? (total - done) / fps : 0.0,
                   tty && done != total ? "" : "\n");
      std::fflush(stderr);
    };
  InterruptGuard guard;
  job.cancel = &g_interrupted;
  const VideoResult r = views::make_video(job);
  if (!a.quiet) std::fprintf(stderr, "occ video: %s\n", r.renderer.c_str());
  std::printf(
      "wrote %s: %lld frames, %dx%d, %s, %.1f s (%.1f frames/s; render %.0f ms/frame, "
      "compose %.0f, encode %.0f, load %.0f)\n",
      a.output.c_str(), (long long)r.frames, r.width, r.height, r.encoder.c_str(), r.seconds,
      r.frames / std::max(r.seconds, 1e-9), r.render_ms / r.frames, r.compose_ms / r.frames,
      r.encode_ms / r.frames, r.load_ms / r.frames);
}

}  // namespace

void add_video_command(CLI::App& app) {
  auto args = std::make_shared<VideoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "video",
      "Render a scene into a video (MP4/H.264, GIF or a PNG folder): ground truth, forecasts side "
      "by side, their difference, or a grid of forecasters; titled panels, time stamps, legend, "
      "per-frame mIoU/IoU and trajectories. See docs/RENDERING.md, \"Videos\".");
  cmd->add_option("scene", args->reference,
                  "DATASET:SCENE, or DATASET:SCENE:FRAME for the anchor walk from FRAME (an index "
                  "or a token); see docs/RENDERING.md, \"Frame references\"");
  cmd->add_option("--data", args->data,
                  "dataset root (older spelling, with --scene; or with a SCENE[:FRAME] reference)");
  cmd->add_option("--scene", args->scene,
                  "scene name with --data (older spelling of DATASET:SCENE)");
  cmd->add_option("-f,--forecast", args->forecasts,
                  "forecast folder (from `occ forecast` or the model); repeat for --layout grid");
  cmd->add_option("--label", args->labels, "panel title per --forecast (default: its method)");
  cmd->add_option("--layout", args->layout,
                  "single (one sequence: the forecast if given, else ground truth), side-by-side "
                  "(truth | forecast), triple (truth | forecast | diff), grid (truth + every "
                  "forecast)")
      ->capture_default_str();
  cmd->add_option("--walk", args->walk,
                  "rolling: every scene frame, each forecast panel showing the prediction made "
                  "--horizon earlier; anchor: one forecast from --anchor, its history then its "
                  "future steps (t = -1.5 s .. +3.0 s)")
      ->capture_default_str();
  cmd->add_option("--horizon", args->horizon,
                  "rolling walk: seconds ahead (0.5 .. 3.0, steps of 0.5)")
      ->capture_default_str();
  cmd->add_option("--anchor", args->anchor,
                  "anchor walk: 0-based index of the last observed frame (default: the first "
                  "frame with a forecast)");
  cmd->add_option("--history", args->history,
                  "anchor walk: observed frames shown before the anchor")
      ->capture_default_str();
  add_camera_options(cmd, args->camera,
                     "camera: bev, chase, front, orbit, overview (follow the ego) or custom (a "
                     "fixed pose in the ego frame)");
  cmd->add_option("--backend", args->backend, "renderer: gl (fast) or embree (ray traced)")
      ->capture_default_str();
  cmd->add_option("--gl", args->gl,
                  "GL context for --backend gl: auto (EGL if it initialises, else OSMesa), egl "
                  "or osmesa")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "video size WIDTHxHEIGHT (MP4 pads odd sizes to even)")
      ->capture_default_str();
  cmd->add_option("--fps", args->fps, "frames per second (scenes are 2 Hz)")->capture_default_str();
  cmd->add_option("-o,--output", args->output,
                  "out.mp4 (H.264), out.gif, or a folder ending in / for PNG frames")
      ->required();
  cmd->add_option("--palette", args->palette, "class colours: occworld or nuscenes")
      ->capture_default_str();
  cmd->add_option("--metric", args->metric,
                  "caption mIoU/IoU convention: occworld (all voxels) or occ3d (camera mask)")
      ->capture_default_str();
  cmd->add_option("--crf", args->crf, "MP4 quality: x264 CRF, 0 (lossless) .. 51; 18-23 is typical")
      ->capture_default_str();
  cmd->add_option("--preset", args->preset, "x264 preset: ultrafast .. veryslow")
      ->capture_default_str();
  cmd->add_option("--ssaa", args->ssaa, "supersampling per axis, 1..4")->capture_default_str();
  cmd->add_flag("--no-shadows", args->no_shadows, "no sun shadows (faster)");
  cmd->add_flag("--no-trajectories", args->no_trajectories, "don't draw ego trajectories");
  cmd->add_flag("--strict-codec", args->strict_codec,
                "fail instead of falling back to MPEG-4 Part 2 when libx264 is missing");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress line");
  cmd->callback([args, cmd] {
    args->walk_given = cmd->count("--walk") > 0;
    args->anchor_given = cmd->count("--anchor") > 0;
    run_video(*args);
  });
}

}  // namespace occ::app
