// make_video(): the scene and forecasts read, the steps planned, each step's panels built by
// make_panel() and run through the frame pipeline. How the frames walk through the forecasts is
// described in docs/RENDERING.md ("Videos").
#include "views/video.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <future>
#include <map>
#include <memory>

#include "analysis/forecast_io.h"
#include "exports/video_compositor.h"
#include "render/camera.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "views/frame_ref.h"
#include "views/panel.h"
#include "views/panel_text.h"
#include "views/video_pipeline.h"

namespace occ::views {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// What one panel of the layout shows.
struct PanelSpec {
  PanelKind kind = PanelKind::Truth;
  int forecaster = -1;  // index into the job's forecasts (Forecast, Diff)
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

struct Forecaster {
  fs::path dir;
  ForecastManifest manifest;
  std::string label;
  // The most recently read forecast (anchor walks reuse it for every step). Only the preparing
  // worker touches it.
  int cached_anchor = -1;
  std::shared_ptr<const Forecast> cached;
};

fs::path sample_path(const Forecaster& f, const Scene& scene, int anchor) {
  return forecast_sample_path(f.dir, scene.name, scene.frames[size_t(anchor)].token);
}

// Reads a forecast (or reuses the cached one).
std::shared_ptr<const Forecast> load_forecast(Forecaster& f, const Scene& scene, int anchor) {
  if (f.cached_anchor == anchor && f.cached) return f.cached;
  auto fc = std::make_shared<Forecast>(read_forecast(
      f.dir, scene.name, scene.frames[size_t(anchor)].token, f.manifest.horizon, f.manifest.grid));
  f.cached_anchor = anchor;
  f.cached = fc;
  return fc;
}

// The planner's view of the forecasters: which frames each predicted from.
StepPlanRequest plan_request(const VideoJob& job, const Scene& scene,
                             const std::vector<Forecaster>& forecasters) {
  StepPlanRequest rq;
  rq.scene = scene.name;
  rq.frames = int(scene.frames.size());
  rq.walk = job.walk;
  rq.horizon_steps = job.horizon_steps;
  rq.anchor = job.anchor;
  rq.history_steps = job.history_steps;
  for (const Forecaster& f : forecasters) {
    StepPlanRequest::Forecaster pf;
    pf.name = f.dir.string();
    pf.horizon = f.manifest.horizon;
    for (int n = 0; n < rq.frames; ++n) {
      std::error_code ec;
      pf.predicted_from.push_back(fs::is_regular_file(sample_path(f, scene, n), ec));
    }
    rq.forecasters.push_back(std::move(pf));
  }
  return rq;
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
  const Scene& scene = *resolve_frame_ref(frame_ref_from_parts(job.data, job.scene), dataset).scene;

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
  if (job.layout != VideoLayout::Single && forecasters.empty())
    throw Error("--forecast", "the layout needs at least one forecast folder");
  if ((job.layout == VideoLayout::SideBySide || job.layout == VideoLayout::Triple) &&
      forecasters.size() > 1)
    throw Error("--forecast", "this layout shows one forecast; use --layout grid for several");
  if (job.horizon_steps < 1) throw Error("--horizon", "must be at least one step (0.5 s)");

  const StepPlan plan = plan_steps(plan_request(job, scene, forecasters));
  const std::vector<VideoStep>& steps = plan.steps;
  const int anchor = plan.anchor;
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
  LegendRequest legend;
  legend.histograms = std::move(histograms);
  legend.palette = job.palette;
  for (const PanelSpec& p : panels) legend.diff = legend.diff || p.kind == PanelKind::Diff;
  if (job.trajectories) {
    legend.truth_path_label = "true ego path";
    if (!forecasters.empty()) legend.predicted_path_label = "predicted";
  }
  VideoCompositor compositor(
      job.width, job.height, int(panels.size()),
      job.layout == VideoLayout::Grid ? PanelArrangement::Grid : PanelArrangement::Row,
      panel_legend(legend));
  const GridSpec spec = truth.begin()->second.spec;
  const PanelRect& pr = compositor.panel(0);
  const Camera camera = choose_camera(job.camera, spec, pr.w, pr.h);
  std::unique_ptr<Renderer> renderer =
      create_renderer(job.backend, RendererOptions{job.gl_context});
  result.renderer = renderer->description();

  RenderScene base;
  base.palette = job.palette;
  base.light.shadows = job.shadows;
  base.quality.supersample = job.supersample;
  base.outputs.depth = false;  // the video needs colour only: skips a pass on GL
  base.outputs.class_id = false;
  PanelStyle style;  // the video look: truth paths from the shown frame, paths over diffs too
  style.paths = job.trajectories;
  style.convention = job.convention;

  VideoWriter writer;
  writer.open(job.output, job.width, job.height, job.fps, job.video);
  result.encoder = writer.encoder_name();
  result.width = job.width;
  result.height = job.height;

  const double t0 = scene.frames.front().timestamp;
  const std::string convention =
      job.convention == MetricConvention::OccWorld ? "OccWorld" : "Occ3D";

  // The CPU half of a video frame, on the pipeline's worker one frame ahead of the renderer:
  // read its forecasts, build each panel (scores, labels, greedy mesh) and the header texts.
  auto prepare = [&](size_t si) {
    PreparedFrame work;
    const VideoStep& step = steps[si];
    const Frame& frame = scene.frames[size_t(step.frame)];
    const auto t_read = Clock::now();
    std::vector<std::shared_ptr<const Forecast>> fcs(forecasters.size());
    for (size_t i = 0; i < forecasters.size(); ++i)
      if (step.picks[i].anchor >= 0)
        fcs[i] = load_forecast(forecasters[i], scene, step.picks[i].anchor);
    work.load_ms = ms_since(t_read);
    work.overlays.resize(panels.size());
    for (size_t p = 0; p < panels.size(); ++p) {
      const PanelSpec& spec_p = panels[p];
      PanelOverlay& o = work.overlays[p];
      PanelSample sample;
      sample.scene = &scene;
      sample.shown = step.frame;
      sample.truth = &truth.at(step.frame);
      if (spec_p.kind == PanelKind::Truth) {
        o.title = "Ground truth";
        o.caption = "ego " + fixed(frame.ego_speed, 1) + " m/s, " +
                    std::string(command_name(frame.command));
      } else {
        const Forecaster& f = forecasters[size_t(spec_p.forecaster)];
        const ForecastPick& pick = step.picks[size_t(spec_p.forecaster)];
        const bool observed = job.walk == VideoWalk::Anchor && step.relative <= 0;
        o.title = spec_p.kind == PanelKind::Diff ? "Difference: " + f.label + " vs truth" : f.label;
        sample.forecast = fcs[size_t(spec_p.forecaster)].get();
        sample.anchor = observed ? anchor : pick.anchor;
        sample.step = observed ? -1 : pick.step;
        if (observed) {
          // Before and at the anchor the forecaster only observes: show what it sees.
          o.caption = spec_p.kind == PanelKind::Diff ? "diff starts at t = +0.5 s"
                      : step.relative == 0           ? "last observed frame"
                                                     : "observed";
        } else if (sample.forecast == nullptr) {
          o.placeholder = step.frame < job.horizon_steps + 4 ? "no forecast yet (needs history)"
                                                             : "no forecast for this frame";
          continue;
        } else {
          sample.where = sample_path(f, scene, pick.anchor).string();
          o.note = job.walk == VideoWalk::Rolling
                       ? "+" + fixed((pick.step + 1) * f.manifest.step_seconds, 1) +
                             " s ahead, made at " +
                             fixed(scene.frames[size_t(pick.anchor)].timestamp - t0, 1) + " s"
                       : "step " + std::to_string(pick.step + 1) + " of " +
                             std::to_string(f.manifest.horizon);
        }
      }
      PanelView view = make_panel(spec_p.kind, sample, base, style);
      if (view.scores) o.caption = video_step_caption(spec_p.kind, view);
      work.to_render.emplace_back(p, prepare_scene(std::move(view.scene), camera));
    }

    FrameOverlay& fo = work.frame;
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
    return work;
  };

  // Step 4: per video frame: render the prepared panels, compose and encode.
  PipelineRun run;
  run.frames = steps.size();
  run.panels = panels.size();
  run.prepare = prepare;
  run.progress = job.progress;
  run.cancel = job.cancel;
  run.cancel_where = job.output.string();
  const PipelineTimes times = run_video_pipeline(run, *renderer, camera, compositor, writer);
  result.load_ms += times.load_ms;
  result.render_ms = times.render_ms;
  result.compose_ms = times.compose_ms;
  const auto t_close = Clock::now();
  writer.close();
  result.encode_ms = times.encode_ms + ms_since(t_close);
  result.frames = int64_t(steps.size());
  result.seconds = ms_since(t_start) / 1000.0;
  return result;
}

}  // namespace occ::views

namespace occ::views {

std::vector<std::string> video_arguments(const VideoJob& j) {
  static const char* const layouts[] = {"single", "side-by-side", "triple", "grid"};
  std::vector<std::string> a{j.data.string() + ":" + j.scene};
  for (const auto& f : j.forecasts) a.insert(a.end(), {"-f", f.string()});
  for (const auto& l : j.labels) a.insert(a.end(), {"--label", l});
  a.insert(a.end(), {"--layout", layouts[int(j.layout)], "--walk",
                     j.walk == VideoWalk::Rolling ? "rolling" : "anchor"});
  if (j.walk == VideoWalk::Rolling) {
    a.insert(a.end(), {"--horizon", exact(j.horizon_steps * kStepSeconds)});
  } else {
    if (j.anchor >= 0) a.insert(a.end(), {"--anchor", std::to_string(j.anchor)});
    a.insert(a.end(), {"--history", std::to_string(j.history_steps)});
  }
  const std::vector<std::string> cam = camera_arguments(j.camera);
  a.insert(a.end(), cam.begin(), cam.end());
  a.insert(a.end(), {"--backend", std::string(backend_name(j.backend)),
                     "--gl",      std::string(gl_context_name(j.gl_context)),
                     "--size",    std::to_string(j.width) + "x" + std::to_string(j.height),
                     "--fps",     exact(j.fps),
                     "-o",        j.output.string(),
                     "--palette", std::string(palette_name(j.palette)),
                     "--metric",  j.convention == MetricConvention::Occ3D ? "occ3d" : "occworld",
                     "--crf",     std::to_string(j.video.crf),
                     "--preset",  j.video.preset,
                     "--ssaa",    std::to_string(j.supersample)});
  if (!j.shadows) a.push_back("--no-shadows");
  if (!j.trajectories) a.push_back("--no-trajectories");
  if (!j.video.allow_fallback) a.push_back("--strict-codec");
  return a;
}

}  // namespace occ::views
