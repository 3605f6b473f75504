// occ video: a scene rendered frame by frame into an MP4, a GIF or a PNG folder: ground truth
// alone, beside a forecast, with the forecast's diff, or a grid of forecasters; titled panels,
// time stamps, legend, per-frame mIoU/IoU captions and trajectories. How the frames walk through
// the forecasts is described in docs/RENDERING.md ("Videos").
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "app/commands.h"
#include "app/serial_worker.h"
#include "app/video_pipeline.h"
#include "exports/video_compositor.h"
#include "exports/video_writer.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const Rgb kTruthTrajectory{40, 220, 90};
const Rgb kPredictedTrajectory{255, 196, 0};

// What one panel shows.
enum class PanelKind { Truth, Forecast, Diff };
struct PanelSpec {
  PanelKind kind = PanelKind::Truth;
  int forecaster = -1;  // index into the job's forecasts (Forecast, Diff)
};

// Which forecast step a forecast panel shows at one video frame.
struct ForecastPick {
  int anchor = -1;  // scene frame index of the forecast's last observed frame; -1 = none
  int step = -1;    // 0-based step: the grid for frame anchor + step + 1
};

// One video frame: the scene frame shown and, per forecaster, the forecast step.
struct VideoStep {
  int frame = 0;
  int relative = 0;  // anchor walk: steps from the anchor (-history..horizon); rolling: 0
  VideoPhase phase = VideoPhase::None;
  std::vector<ForecastPick> picks;  // per forecaster
};

struct Forecaster {
  fs::path dir;
  ForecastManifest manifest;
  std::string label;
  // The most recently read forecast (anchor walks reuse it for every step).
  int cached_anchor = -1;
  std::shared_ptr<const Forecast> cached;
};

std::vector<PanelSpec> panels_for(VideoLayout layout, int forecasters) {
  std::vector<PanelSpec> panels;
  switch (layout) {
    case VideoLayout::Single:
      panels.push_back(forecasters > 0 ? PanelSpec{PanelKind::Forecast, 0} : PanelSpec{});
      break;
    case VideoLayout::SideBySide:
      panels = {PanelSpec{}, PanelSpec{PanelKind::Forecast, 0}};
      break;
    case VideoLayout::Triple:
      panels = {PanelSpec{}, PanelSpec{PanelKind::Forecast, 0}, PanelSpec{PanelKind::Diff, 0}};
      break;
    case VideoLayout::Grid:
      panels.push_back(PanelSpec{});
      for (int i = 0; i < forecasters; ++i) panels.push_back(PanelSpec{PanelKind::Forecast, i});
      break;
  }
  return panels;
}

bool forecast_exists(const Forecaster& f, const Scene& scene, int anchor) {
  if (anchor < 0 || anchor >= int(scene.frames.size())) return false;
  std::error_code ec;
  return fs::is_regular_file(
      forecast_sample_path(f.dir, scene.name, scene.frames[size_t(anchor)].token), ec);
}

// Step 1 of the pipeline: the list of video frames for the walk.
std::vector<VideoStep> plan_steps(const VideoJob& job, const Scene& scene,
                                  const std::vector<Forecaster>& forecasters, int& anchor_out) {
  const int n_frames = int(scene.frames.size());
  std::vector<VideoStep> steps;
  if (job.walk == VideoWalk::Rolling) {
    for (int n = 0; n < n_frames; ++n) {
      VideoStep s;
      s.frame = n;
      for (const Forecaster& f : forecasters) {
        const int a = n - job.horizon_steps;
        s.picks.push_back(forecast_exists(f, scene, a) ? ForecastPick{a, job.horizon_steps - 1}
                                                       : ForecastPick{});
      }
      steps.push_back(std::move(s));
    }
    anchor_out = -1;
    return steps;
  }

  // Anchor walk: choose the anchor (the first frame with a forecast, unless given).
  int anchor = job.anchor;
  if (anchor < 0) {
    if (forecasters.empty()) {
      anchor = std::min(job.history_steps, n_frames - 1);
    } else {
      for (int a = 0; a < n_frames && anchor < 0; ++a)
        if (forecast_exists(forecasters[0], scene, a)) anchor = a;
      if (anchor < 0)
        throw Error(forecasters[0].dir.string(),
                    "has no forecast for any frame of scene '" + scene.name + "'");
    }
  }
  if (anchor >= n_frames)
    throw Error("--anchor", "scene '" + scene.name + "' has " + std::to_string(n_frames) +
                                " frames; anchor " + std::to_string(anchor) + " is out of range");
  for (const Forecaster& f : forecasters)
    if (!forecast_exists(f, scene, anchor))
      throw Error(
          forecast_sample_path(f.dir, scene.name, scene.frames[size_t(anchor)].token).string(),
          "no forecast for anchor frame " + std::to_string(anchor) +
              " (the anchor must be a frame the forecaster predicted from; see forecast.json)");
  const int horizon = forecasters.empty() ? kFutureSteps : forecasters[0].manifest.horizon;
  for (int r = -job.history_steps; r <= horizon; ++r) {
    const int n = anchor + r;
    if (n < 0 || n >= n_frames) continue;
    VideoStep s;
    s.frame = n;
    s.relative = r;
    s.phase = r < 0 ? VideoPhase::History : r == 0 ? VideoPhase::Now : VideoPhase::Future;
    for (const Forecaster& f : forecasters)
      // At the anchor itself (step -1) the forecast is read for its predicted path only.
      s.picks.push_back(r > 0 && r <= f.manifest.horizon ? ForecastPick{anchor, r - 1}
                        : r == 0                         ? ForecastPick{anchor, -1}
                                                         : ForecastPick{});
    steps.push_back(std::move(s));
  }
  anchor_out = anchor;
  return steps;
}

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string signed_seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f s", t);
  if (std::abs(t) < 0.05) return "0.0 s";
  return buf;
}

std::string compact_count(uint64_t n) {
  if (n >= 10000) return fixed(n / 1000.0, 0) + "k";
  if (n >= 1000) return fixed(n / 1000.0, 1) + "k";
  return std::to_string(n);
}

TrajectoryOverlay truth_overlay(const Frame& frame, bool dashed) {
  TrajectoryOverlay o;
  for (size_t i = 0; i < frame.ego_future.points.size(); ++i)
    if (i >= frame.ego_future.valid.size() || frame.ego_future.valid[i])
      o.points.emplace_back(float(frame.ego_future.points[i].x()),
                            float(frame.ego_future.points[i].y()));
  o.color = kTruthTrajectory;
  o.style = dashed ? TrajectoryStyle::Dashed : TrajectoryStyle::Solid;
  o.radius = dashed ? 0.13f : 0.18f;
  o.label = "ground truth";
  return o;
}

// The predicted waypoints still ahead at the shown frame, moved from the anchor's ego frame into
// the shown frame's: the forecast grid of step s is in frame (anchor + s + 1)'s ego frame.
std::optional<TrajectoryOverlay> predicted_overlay(const Scene& scene, const Forecast& fc,
                                                   int anchor, int shown, int first_point) {
  const auto& pts = fc.ego_trajectory.points;
  if (first_point < 0 || first_point + 1 >= int(pts.size()) + 1) return std::nullopt;
  const Eigen::Isometry3d to_shown = scene.frames[size_t(shown)].ego_to_global.inverse() *
                                     scene.frames[size_t(anchor)].ego_to_global;
  auto move = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector3d q = to_shown * Eigen::Vector3d(p.x(), p.y(), 0);
    return Eigen::Vector2f(float(q.x()), float(q.y()));
  };
  TrajectoryOverlay o;
  o.start = first_point == 0 ? move(Eigen::Vector2d::Zero()) : move(pts[size_t(first_point - 1)]);
  for (size_t i = size_t(first_point); i < pts.size(); ++i) o.points.push_back(move(pts[i]));
  if (o.points.empty()) return std::nullopt;
  o.color = kPredictedTrajectory;
  o.label = "predicted";
  return o;
}

struct DiffCounts {
  uint64_t wrong = 0, false_positive = 0, false_negative = 0;
};
DiffCounts count_diff(const OccupancyGrid& pred, const OccupancyGrid& truth) {
  DiffCounts d;
  const size_t n = std::min(pred.semantics.size(), truth.semantics.size());
  for (size_t i = 0; i < n; ++i) {
    const uint8_t p = pred.semantics[i], t = truth.semantics[i];
    if (p == t) continue;
    if (t == kFree)
      ++d.false_positive;
    else if (p == kFree)
      ++d.false_negative;
    else
      ++d.wrong;
  }
  return d;
}

// Reads a forecast (or reuses the cached one) and checks its grid against the truth's.
std::shared_ptr<const Forecast> load_forecast(Forecaster& f, const Scene& scene, int anchor) {
  if (f.cached_anchor == anchor && f.cached) return f.cached;
  auto fc = std::make_shared<Forecast>(read_forecast(
      f.dir, scene.name, scene.frames[size_t(anchor)].token, f.manifest.horizon, f.manifest.grid));
  f.cached_anchor = anchor;
  f.cached = fc;
  return fc;
}

}  // namespace

VideoResult make_video(const VideoJob& job) {
  const auto t_start = Clock::now();
  VideoResult result;

  // Step 1: the output's format (fail before any work), the dataset, the scene and the forecasts.
  if (!video_format_for_path(job.output))
    throw Error(job.output.string(),
                "unknown video format '" + job.output.extension().string() +
                    "'; use .mp4, .gif or a folder (ending in /) for PNG frames");
  const Dataset dataset = read_dataset(job.data);
  const Scene* scene_ptr = dataset.find_scene(job.scene);
  if (!scene_ptr) {
    std::string known;
    for (size_t i = 0; i < dataset.scenes.size() && i < 8; ++i)
      known += (i ? ", " : "") + dataset.scenes[i].name;
    if (dataset.scenes.size() > 8) known += ", ...";
    throw Error(job.data.string(),
                "dataset has no scene '" + job.scene + "' (it has " + known + ")");
  }
  const Scene& scene = *scene_ptr;
  if (scene.frames.empty())
    throw Error(job.data.string(), "scene '" + job.scene + "' has no frames");

  std::vector<Forecaster> forecasters;
  for (size_t i = 0; i < job.forecasts.size(); ++i) {
    Forecaster f;
    f.dir = job.forecasts[i];
    f.manifest = read_forecast_manifest(f.dir);
    f.label = i < job.labels.size() && !job.labels[i].empty() ? job.labels[i] : f.manifest.method;
    if (job.walk == VideoWalk::Rolling && job.horizon_steps > f.manifest.horizon)
      throw Error(f.dir.string(), "forecasts " + std::to_string(f.manifest.horizon) +
                                      " steps; --horizon asks for " +
                                      std::to_string(job.horizon_steps));
    forecasters.push_back(std::move(f));
  }
  const bool needs_forecast = job.layout != VideoLayout::Single;
  if (needs_forecast && forecasters.empty())
    throw Error("--forecast", "the layout needs at least one forecast folder");
  if ((job.layout == VideoLayout::SideBySide || job.layout == VideoLayout::Triple) &&
      forecasters.size() > 1)
    throw Error("--forecast", "this layout shows one forecast; use --layout grid for several");
  if (job.horizon_steps < 1) throw Error("--horizon", "must be at least one step (0.5 s)");

  int anchor = -1;
  const std::vector<VideoStep> steps = plan_steps(job, scene, forecasters, anchor);
  if (steps.empty()) throw Error(job.scene, "nothing to show");

  // Step 2: every ground-truth frame the video shows, read once (they also fix the legend).
  auto t_load = Clock::now();
  // Two readers (inflating is most of it): every other frame on a second thread.
  std::vector<int> shown;
  for (const VideoStep& s : steps)
    if (std::find(shown.begin(), shown.end(), s.frame) == shown.end()) shown.push_back(s.frame);
  std::vector<OccupancyGrid> grids(shown.size());
  std::vector<ClassHistogram> histograms(shown.size());
  auto read_every_other = [&](size_t first) {
    for (size_t i = first; i < shown.size(); i += 2) {
      grids[i] =
          read_labels_npz(frame_labels_path(dataset.root, scene, scene.frames[size_t(shown[i])]));
      histograms[i] = grids[i].histogram();
    }
  };
  {
    std::future<void> odd = std::async(std::launch::async, read_every_other, size_t(1));
    read_every_other(0);  // if it throws, odd's destructor waits for the second reader
    odd.get();            // rethrows the second reader's error (naming the file)
  }
  std::map<int, OccupancyGrid> truth;
  for (size_t i = 0; i < shown.size(); ++i) truth.emplace(shown[i], std::move(grids[i]));
  result.load_ms += ms_since(t_load);

  // Step 3: the layout, the legend and the renderer.
  const std::vector<PanelSpec> panels = panels_for(job.layout, int(forecasters.size()));
  bool has_diff = false;
  for (const PanelSpec& p : panels) has_diff = has_diff || p.kind == PanelKind::Diff;
  std::vector<LegendItem> legend = class_legend_items(classes_present(histograms), job.palette);
  if (has_diff)
    for (auto [label, name] : {std::pair{kPixelWrongClass, "wrong class"},
                               std::pair{kPixelFalsePositive, "false positive"},
                               std::pair{kPixelFalseNegative, "false negative"}})
      legend.push_back({Color::from(diff_color(label)), name});
  if (job.trajectories) {
    legend.push_back({Color::from(kTruthTrajectory), "true ego path", true, false});
    if (!forecasters.empty())
      legend.push_back({Color::from(kPredictedTrajectory), "predicted", true});
  }
  VideoCompositor compositor(
      job.width, job.height, int(panels.size()),
      job.layout == VideoLayout::Grid ? PanelArrangement::Grid : PanelArrangement::Row,
      std::move(legend));
  const GridSpec spec = truth.begin()->second.spec;
  const PanelRect& pr = compositor.panel(0);
  const Camera camera = camera_preset(job.view, spec, pr.w, pr.h);
  std::unique_ptr<Renderer> renderer = create_renderer(job.backend);

  RenderScene base;
  base.palette = job.palette;
  base.light.shadows = job.shadows;
  base.quality.supersample = job.supersample;
  base.outputs.depth = false;  // the video needs colour only: skips a pass on GL
  base.outputs.class_id = false;

  VideoWriter writer;
  writer.open(job.output, job.width, job.height, job.fps, job.video);
  result.encoder = writer.encoder_name();
  result.width = job.width;
  result.height = job.height;

  const double t0 = scene.frames.front().timestamp;
  const std::string convention =
      job.convention == MetricConvention::OccWorld ? "OccWorld" : "Occ3D";
  // Composing and encoding a frame run on a worker thread while the next frame renders (x264 and
  // llvmpipe share the two cores), so the panels are double-buffered: the worker composes from
  // one set while the renderer writes the other. At most one worker task runs at a time.
  std::vector<ImageRGBA> rendered[2] = {std::vector<ImageRGBA>(panels.size()),
                                        std::vector<ImageRGBA>(panels.size())};
  int current = 0;
  struct FinishTimes {
    double compose_ms = 0, encode_ms = 0;
  };
  SerialWorker finisher;               // composes and encodes, one frame behind the renderer
  std::future<FinishTimes> finishing;  // compose + add_frame of the previous frame
  // The CPU half of a video frame, done on a worker thread one frame ahead of the renderer:
  // read its forecasts, score them, and build each panel's scene geometry (labels, greedy mesh),
  // so the main thread only draws. Only this worker touches the forecasters' caches.
  struct StepWork {
    std::vector<PanelOverlay> overlays;
    std::vector<std::pair<size_t, std::shared_ptr<const PreparedScene>>>
        to_render;  // (panel, scene)
    double load_ms = 0;
  };
  auto build_step = [&](size_t si) {
    StepWork work;
    const VideoStep& step = steps[si];
    const Frame& frame = scene.frames[size_t(step.frame)];
    const OccupancyGrid& gt = truth.at(step.frame);
    const auto t_read = Clock::now();
    std::vector<std::shared_ptr<const Forecast>> fcs(forecasters.size());
    for (size_t i = 0; i < forecasters.size(); ++i)
      if (step.picks[i].anchor >= 0)
        fcs[i] = load_forecast(forecasters[i], scene, step.picks[i].anchor);
    work.load_ms = ms_since(t_read);
    std::vector<PanelOverlay>& overlays = work.overlays;
    overlays.resize(panels.size());
    for (size_t p = 0; p < panels.size(); ++p) {
      const PanelSpec& spec_p = panels[p];
      PanelOverlay& o = overlays[p];
      RenderScene rs = base;
      const bool history = job.walk == VideoWalk::Anchor && step.relative <= 0;

      if (spec_p.kind == PanelKind::Truth) {
        o.title = "Ground truth";
        o.caption = "ego " + fixed(frame.ego_speed, 1) + " m/s, " +
                    std::string(command_name(frame.command));
        rs.grid = gt;
        if (job.trajectories) rs.trajectories.push_back(truth_overlay(frame, false));
      } else {
        const Forecaster& f = forecasters[size_t(spec_p.forecaster)];
        const ForecastPick& pick = step.picks[size_t(spec_p.forecaster)];
        const Forecast* fc = fcs[size_t(spec_p.forecaster)].get();
        o.title = spec_p.kind == PanelKind::Diff ? "Difference: " + f.label + " vs truth" : f.label;
        if (history) {
          // Before and at the anchor the forecaster only observes: show what it sees.
          rs.grid = gt;
          o.caption = step.relative == 0 ? "last observed frame" : "observed";
          if (job.trajectories) {
            rs.trajectories.push_back(truth_overlay(frame, true));
            if (step.relative == 0 && fc)
              if (auto t = predicted_overlay(scene, *fc, anchor, step.frame, 0))
                rs.trajectories.push_back(*t);
          }
          if (spec_p.kind == PanelKind::Diff) {
            o.caption = "diff starts at t = +0.5 s";
            rs.truth = gt;
          }
        } else if (!fc) {
          o.placeholder = step.frame < job.horizon_steps + 4 ? "no forecast yet (needs history)"
                                                             : "no forecast for this frame";
          continue;
        } else {
          const OccupancyGrid& pred = fc->steps.at(size_t(pick.step));
          if (pred.spec != gt.spec)
            throw Error(
                forecast_sample_path(f.dir, scene.name, scene.frames[size_t(pick.anchor)].token)
                    .string(),
                "forecast grid differs from the ground truth's grid");
          OccupancyMetrics metrics(1, job.convention);
          metrics.add(0, pred, gt, scene.name + "/" + frame.token);
          const StepScores sc = metrics.scores(0);
          const double ahead = (pick.step + 1) * f.manifest.step_seconds;
          if (spec_p.kind == PanelKind::Diff) {
            const DiffCounts d = count_diff(pred, gt);
            o.caption = "wrong " + compact_count(d.wrong) + "  FP " +
                        compact_count(d.false_positive) + "  FN " + compact_count(d.false_negative);
            rs.truth = gt;
          } else {
            o.caption = "mIoU " + fixed(100 * sc.miou, 1) + "  IoU " + fixed(100 * sc.iou, 1);
          }
          o.note = job.walk == VideoWalk::Rolling
                       ? "+" + fixed(ahead, 1) + " s ahead, made at " +
                             fixed(scene.frames[size_t(pick.anchor)].timestamp - t0, 1) + " s"
                       : "step " + std::to_string(pick.step + 1) + " of " +
                             std::to_string(f.manifest.horizon);
          rs.grid = pred;
          if (job.trajectories) {
            rs.trajectories.push_back(truth_overlay(frame, true));
            if (auto t = predicted_overlay(scene, *fc, pick.anchor, step.frame, pick.step + 1))
              rs.trajectories.push_back(*t);
          }
        }
      }
      work.to_render.emplace_back(p, prepare_scene(std::move(rs), camera));
    }
    return work;
  };
  // Declared after everything build_step reads, so that an exception waits for it first.
  SerialWorker preparer;
  std::future<StepWork> next_step = preparer.submit([&build_step] { return build_step(0); });

  // Step 4: per video frame: take the prepared panels, render them, compose and encode.
  for (size_t si = 0; si < steps.size(); ++si) {
    if (job.cancel && job.cancel->load())
      throw Error(job.output.string(), "interrupted; no video written");
    const VideoStep& step = steps[si];
    const Frame& frame = scene.frames[size_t(step.frame)];

    StepWork work = next_step.get();  // rethrows a read error (naming the file)
    result.load_ms += work.load_ms;
    if (si + 1 < steps.size())
      next_step = preparer.submit([&build_step, si] { return build_step(si + 1); });
    std::vector<PanelOverlay> overlays = std::move(work.overlays);
    std::vector<const ImageRGBA*> images(panels.size(), nullptr);

    // The panels render one after another. Rendering them at the same time on one GL context
    // each (one thread each) measured ~4 % more frames/s but crashed once in llvmpipe/OSMesa in
    // ~10 runs of the video tests, so it is not done.
    const auto t_render = Clock::now();
    for (auto& [p, prepared] : work.to_render)
      rendered[current][p] = renderer->render(*prepared, camera).color;
    result.render_ms += ms_since(t_render);
    for (auto& [p, prepared] : work.to_render) images[p] = &rendered[current][p];

    FrameOverlay fo;
    fo.heading = scene.name;
    fo.subheading = "frame " + std::to_string(step.frame + 1) + " / " +
                    std::to_string(scene.frames.size()) + "   " + frame.token.substr(0, 12);
    const double scene_t = frame.timestamp - t0;
    if (job.walk == VideoWalk::Anchor) {
      fo.time_label = "t = " + signed_seconds(step.relative * kStepSeconds);
      fo.phase = step.phase;
      fo.timeline_steps = int(steps.size());
      fo.timeline_history = 0;
      for (const VideoStep& s : steps) fo.timeline_history += s.relative <= 0;
      fo.timeline_current = int(si);
      fo.right_text = forecasters.empty()
                          ? "scene time " + fixed(scene_t, 1) + " s"
                          : "forecast from frame " + std::to_string(anchor + 1) + " (t = 0)\n" +
                                "mIoU/IoU: " + convention + " convention, this frame";
    } else {
      fo.time_label = "t = " + fixed(scene_t, 1) + " s";
      fo.timeline_steps = int(scene.frames.size());
      fo.timeline_history = int(scene.frames.size());
      fo.timeline_current = step.frame;
      fo.right_text = forecasters.empty()
                          ? "ground truth"
                          : "forecasts " + fixed(job.horizon_steps * kStepSeconds, 1) +
                                " s ahead\nmIoU/IoU: " + convention + " convention, this frame";
    }

    if (finishing.valid()) {
      const FinishTimes t = finishing.get();  // rethrows a write error
      result.compose_ms += t.compose_ms;
      result.encode_ms += t.encode_ms;
      if (job.progress) job.progress(int64_t(si), int64_t(steps.size()));
    }
    finishing = finisher.submit([&compositor, &writer, images = std::move(images),
                                 overlays = std::move(overlays), fo = std::move(fo)] {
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

  const auto t_close = Clock::now();
  if (finishing.valid()) {
    const FinishTimes t = finishing.get();
    result.compose_ms += t.compose_ms;
    result.encode_ms += t.encode_ms;
  }
  if (job.progress) job.progress(int64_t(steps.size()), int64_t(steps.size()));
  writer.close();
  result.encode_ms += ms_since(t_close);
  result.frames = int64_t(steps.size());
  result.seconds = ms_since(t_start) / 1000.0;
  return result;
}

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
  std::string data, scene, output, layout = "side-by-side", view = "chase", backend = "gl";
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
};

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w < 16 || h < 16 || w > 16384 || h > 16384)
    throw Error("--size", "expected WIDTHxHEIGHT (16..16384), got '" + s + "'");
  return {w, h};
}

void run_video(const VideoArgs& a) {
  VideoJob job;
  job.data = a.data;
  job.scene = a.scene;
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
                "expected a multiple of 0.5 s (0.5 .. 3.0), got " + fixed(a.horizon, 2));
  job.horizon_steps = int(std::lround(steps));
  job.anchor = a.anchor;
  if (a.history < 0) throw Error("--history", "must be >= 0");
  job.history_steps = a.history;
  job.view = a.view;
  const auto backend = parse_backend(a.backend);
  if (!backend) throw Error("--backend", "expected gl or embree, got '" + a.backend + "'");
  job.backend = *backend;
  std::tie(job.width, job.height) = parse_size(a.size);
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
  const VideoResult r = make_video(job);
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
  cmd->add_option("--data", args->data, "dataset root (holds occ_infos.json and gts/)")->required();
  cmd->add_option("--scene", args->scene, "scene name, e.g. scene-0001")->required();
  cmd->add_option("--forecast", args->forecasts,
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
  cmd->add_option("--view", args->view,
                  "camera preset: bev, chase, front, orbit, overview (follows the ego)")
      ->capture_default_str();
  cmd->add_option("--backend", args->backend, "renderer: gl (fast) or embree (ray traced)")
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
  cmd->callback([args] { run_video(*args); });
}

}  // namespace occ::app
