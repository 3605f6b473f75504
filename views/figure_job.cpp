#include "views/figure_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "exports/figure.h"
#include "exports/page.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "views/frame_ref.h"
#include "views/panel.h"
#include "views/panel_text.h"

namespace occ::views {
namespace {

std::vector<int> parse_steps(const std::string& text, int horizon) {
  std::vector<int> steps;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    int s = 0;
    try {
      s = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || s < 1 || s > horizon)
      throw Error("--steps", "'" + item + "' is not a future step 1.." + std::to_string(horizon) +
                                 " (step s is at s x 0.5 s)");
    steps.push_back(s);
  }
  if (steps.empty()) throw Error("--steps", "no steps given");
  return steps;
}

// One panel to render: the scene (grid, optional truth for diffs, overlays) and its caption.
struct PanelJob {
  RenderScene scene;
  std::string caption;
};

}  // namespace

void make_figure(const FigureJob& a) {
  auto t0 = std::chrono::steady_clock::now();
  if (a.outputs.empty()) throw Error("-o", "give at least one output file (.png, .pdf or .svg)");
  for (const auto& o : a.outputs) {
    page_format_for_path(o);
    AtomicFile probe(o);  // fails now, naming the path, if its folder cannot be made
  }
  if (a.forecasts.empty()) throw Error("--forecast", "give at least one forecast folder");
  if (!a.labels.empty() && a.labels.size() != a.forecasts.size())
    throw Error("--label", std::to_string(a.labels.size()) + " labels for " +
                               std::to_string(a.forecasts.size()) + " forecasts");
  auto backend = parse_backend(a.backend);
  if (!backend) throw Error("--backend", "expected embree or gl, got '" + a.backend + "'");
  const auto gl = parse_gl_context(a.gl);
  if (!gl) throw Error("--gl", "expected auto, egl or osmesa, got '" + a.gl + "'");
  auto palette = parse_palette(a.palette);
  if (!palette) throw Error("--palette", "expected occworld or nuscenes, got '" + a.palette + "'");
  auto convention = parse_convention(a.convention);
  if (!convention)
    throw Error("--metric", "expected occworld or occ3d, got '" + a.convention + "'");
  auto diff_mode = parse_diff_mode(a.diff_mode);
  if (!diff_mode) throw Error("--diff-mode", "expected all or errors, got '" + a.diff_mode + "'");
  if (a.diff != "first" && a.diff != "all" && a.diff != "none")
    throw Error("--diff", "expected first, all or none, got '" + a.diff + "'");
  if (a.theme != "light" && a.theme != "dark") throw Error("--theme", "expected light or dark");
  if (a.quality != "draft" && a.quality != "high")
    throw Error("--quality", "expected draft or high");
  if (!(a.aspect >= 0.5 && a.aspect <= 3)) throw Error("--aspect", "expected 0.5 .. 3");

  // Step 1: the sample (DATASET:SCENE:FRAME, or the older --data D --sample SCENE/FRAME), its
  // ground truth and the forecasts of it.
  if (a.reference.empty() == a.sample.empty())
    throw Error("occ figure",
                "give the sample once: DATASET:SCENE:FRAME (or --data D --sample SCENE/FRAME)");
  const FrameRef ref = a.reference.empty() ? parse_frame_ref(a.sample, a.data)
                                           : parse_frame_ref(a.reference, a.data);
  if (a.reference.empty() && a.data.empty()) throw Error("--sample", "needs --data DATASET");
  if (ref.dataset.empty() || !ref.names_frame())
    throw Error(ref.text, "occ figure needs a frame of a dataset (DATASET:SCENE:FRAME)");
  Dataset ds = read_dataset(ref.dataset);
  const ResolvedRef resolved = resolve_frame_ref(ref, ds);
  const Scene* scene = resolved.scene;
  const int anchor = resolved.frame;
  const Frame& current = scene->frames[size_t(anchor)];
  struct Forecaster {
    std::string label;
    ForecastManifest manifest;
    Forecast forecast;
  };
  std::vector<Forecaster> forecasters;
  int horizon = kFutureSteps;
  for (size_t i = 0; i < a.forecasts.size(); ++i) {
    Forecaster f;
    f.manifest = read_forecast_manifest(a.forecasts[i]);
    f.forecast = read_forecast(a.forecasts[i], scene->name, current.token, f.manifest.horizon,
                               f.manifest.grid);
    f.label = a.labels.empty() ? f.manifest.method : a.labels[i];
    horizon = std::min(horizon, f.manifest.horizon);
    forecasters.push_back(std::move(f));
  }
  std::vector<int> steps = parse_steps(a.steps, horizon);
  const int last = anchor + *std::max_element(steps.begin(), steps.end());
  if (last >= int(scene->frames.size()))
    throw Error(ref.text, "the scene ends " + std::to_string(last - int(scene->frames.size()) + 1) +
                              " frame(s) before the last step asked for; pick an earlier sample");
  std::vector<OccupancyGrid> truth;
  for (int s : steps) {
    const Frame& f = scene->frames[size_t(anchor + s)];
    truth.push_back(read_labels_npz(frame_labels_path(ds.root, *scene, f)));
    for (const Forecaster& fc : forecasters)
      if (fc.forecast.steps[size_t(s - 1)].spec != truth.back().spec)
        throw Error(a.forecasts.front(), "forecast grid of step " + std::to_string(s) +
                                             " differs from the ground truth's grid");
  }

  // Step 2: the panels: one row per forecaster between the truth and the diffs.
  RenderScene base;
  base.palette = *palette;
  base.diff_mode = *diff_mode;
  base.background.kind = BackgroundKind::Transparent;
  base.background.ground_plane = false;
  base.quality.supersample = a.quality == "high" ? 2 : 1;
  base.quality.ambient_occlusion = a.quality == "high" && *backend == Backend::Embree;
  base.outputs.depth = false;
  base.outputs.class_id = false;
  // The figure look of the shared panels: the true path is the rest of the anchor's future (the
  // span the prediction covers), no paths over diffs, thicker tubes for small panels.
  PanelStyle style;
  style.paths = !a.no_trajectories;
  style.paths_on_diff = false;
  style.truth_source = TruthPathSource::Anchor;
  style.truth = {TrajectoryStyle::Solid, 0.2f};
  style.truth_reference = {TrajectoryStyle::Dashed, 0.14f};
  style.predicted = {TrajectoryStyle::Solid, 0.2f};
  style.convention = *convention;

  FigureSpec spec;
  spec.theme = a.theme == "dark" ? FigureTheme::Dark : FigureTheme::Light;
  spec.dpi = a.dpi;
  spec.width_pt = a.width_in * 72.0;
  spec.font_size = a.font_size;
  std::vector<std::vector<PanelJob>> jobs;
  // One row of panels of `kind`: each column shows future step steps[c] of the sample.
  auto add_row = [&](std::string label, bool separated, PanelKind kind, const Forecaster* fc,
                     size_t f) {
    spec.rows.push_back(
        FigureRow{std::move(label), std::vector<FigureCell>(steps.size()), separated});
    jobs.emplace_back(steps.size());
    for (size_t c = 0; c < steps.size(); ++c) {
      const int s = steps[c];
      PanelSample sample;
      sample.scene = scene;
      sample.shown = anchor + s;
      sample.truth = &truth[c];
      sample.anchor = anchor;
      if (fc) {
        sample.forecast = &fc->forecast;
        sample.step = s - 1;
        sample.where = forecast_sample_path(a.forecasts[f], scene->name, current.token).string();
      }
      PanelView view = make_panel(kind, sample, base, style);
      const Trajectory& path = fc ? fc->forecast.ego_trajectory : current.ego_future;
      jobs.back()[c] = PanelJob{std::move(view.scene),
                                figure_caption(kind, view, waypoint_distance(path, s - 1))};
    }
  };
  add_row("Ground truth", false, PanelKind::Truth, nullptr, 0);
  for (int s : steps) spec.column_titles.push_back("t = +" + fixed(s * kStepSeconds, 1) + " s");
  for (size_t f = 0; f < forecasters.size(); ++f)
    add_row(forecasters[f].label, false, PanelKind::Forecast, &forecasters[f], f);
  size_t diff_rows = a.diff == "none" ? 0 : a.diff == "first" ? 1 : forecasters.size();
  for (size_t f = 0; f < diff_rows; ++f)
    add_row(diff_rows == 1 && forecasters.size() == 1 ? "Diff" : "Diff: " + forecasters[f].label,
            f == 0, PanelKind::Diff, &forecasters[f], f);

  // Step 3: render. A small probe pass finds the content's box in the shared camera; the final
  // pass renders just large enough that this box comes out at the panel's pixel width.
  std::unique_ptr<Renderer> renderer = create_renderer(*backend, RendererOptions{*gl});
  const GridSpec& spec_grid = truth.front().spec;
  const double panel_pt = figure_panel_width(spec);
  const int panel_px = std::max(16, int(std::lround(panel_pt * a.dpi / 72.0)));
  const size_t all_panels = jobs.size() * steps.size() * (a.no_crop ? 1 : 2);
  size_t done_before = 0;
  auto render_all = [&](int w, int h, const char* what, std::vector<std::vector<ImageRGBA>>& out) {
    Camera cam = camera_preset(a.view, spec_grid, w, h);
    size_t total = jobs.size() * steps.size(), done = 0;
    out.assign(jobs.size(), std::vector<ImageRGBA>(steps.size()));
    for (size_t r = 0; r < jobs.size(); ++r)
      for (size_t c = 0; c < steps.size(); ++c) {
        out[r][c] = renderer->render(jobs[r][c].scene, cam).color;
        ++done;
        if (a.progress)
          a.progress(done_before + done, all_panels);
        else if (!a.quiet)
          std::fprintf(stderr, "\rfigure: %s %zu/%zu panels", what, done, total);
      }
    done_before += done;
    if (!a.progress && !a.quiet) std::fprintf(stderr, "\n");
  };
  std::vector<std::vector<ImageRGBA>> images;
  double u0 = 0, v0 = 0, u1 = 1, v1 = 1;
  if (!a.no_crop) {
    const int pw = 240, ph = int(std::lround(pw / a.aspect));
    std::vector<std::vector<ImageRGBA>> probe;
    for (auto& row : jobs)
      for (auto& j : row) {
        j.scene.quality.supersample = 1;
        j.scene.quality.ambient_occlusion = false;
      }
    render_all(pw, ph, "probing", probe);
    std::optional<PixelRect> box;
    for (const auto& row : probe)
      for (const auto& img : row)
        if (auto b = content_bounds(img)) box = box ? union_bounds(*box, *b) : *b;
    if (box) {
      // A margin of 1.5% of the frame, so that nothing touches the panel edge.
      const double m = 0.015;
      u0 = std::max(0.0, double(box->x0) / pw - m), u1 = std::min(1.0, double(box->x1) / pw + m);
      v0 = std::max(0.0, double(box->y0) / ph - m), v1 = std::min(1.0, double(box->y1) / ph + m);
    }
    for (auto& row : jobs)
      for (auto& j : row) j.scene.quality = base.quality;
  }
  const int full_w = int(std::ceil(panel_px / (u1 - u0)));
  const int full_h = int(std::lround(full_w / a.aspect));
  render_all(full_w, full_h, "rendering", images);
  PixelRect crop{int(std::floor(u0 * full_w)), int(std::floor(v0 * full_h)), 0, 0};
  crop.x1 = crop.x0 + panel_px;
  crop.y1 = std::min(full_h, int(std::ceil(v1 * full_h)));
  for (size_t r = 0; r < jobs.size(); ++r)
    for (size_t c = 0; c < steps.size(); ++c)
      spec.rows[r].cells[c] = FigureCell{crop_image(images[r][c], crop), jobs[r][c].caption};

  // Step 4: title, legend, and every output from the same layout.
  std::string method_list;
  for (size_t f = 0; f < forecasters.size(); ++f)
    method_list += (f ? ", " : "") + forecasters[f].label;
  spec.title = a.title.empty() ? "Occupancy forecasts of " + scene->name : a.title;
  spec.subtitle = "sample " + current.token.substr(0, 12) + " · " + method_list +
                  " vs ground truth · " + std::string(convention_name(*convention)) +
                  " mIoU (%) per panel";
  LegendRequest legend;
  for (const auto& g : truth) legend.histograms.push_back(g.histogram());
  for (const auto& f : forecasters)
    for (int s : steps) legend.histograms.push_back(f.forecast.steps[size_t(s - 1)].histogram());
  legend.palette = *palette;
  legend.diff = diff_rows > 0;
  if (!a.no_trajectories) {
    legend.truth_path_label = "ground-truth path";
    legend.predicted_path_label = "predicted path";
  }
  spec.legend = panel_legend(legend);
  for (const auto& out : a.outputs) {
    write_figure(out, spec);
    if (!a.quiet) std::printf("wrote %s\n", out.c_str());
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet)
    std::printf("figure: %zu x %zu panels of %d x %d px (%s, %s), %.1f s\n", spec.rows.size(),
                steps.size(), spec.rows[0].cells[0].image.width, spec.rows[0].cells[0].image.height,
                std::string(backend_name(*backend)).c_str(), renderer->description().c_str(),
                seconds);
}

std::vector<std::string> figure_arguments(const FigureJob& j) {
  std::vector<std::string> a;
  if (!j.reference.empty()) a.push_back(j.reference);
  if (!j.data.empty()) a.insert(a.end(), {"--data", j.data});
  if (!j.sample.empty()) a.insert(a.end(), {"--sample", j.sample});
  for (const auto& f : j.forecasts) a.insert(a.end(), {"-f", f});
  for (const auto& l : j.labels) a.insert(a.end(), {"--label", l});
  for (const auto& o : j.outputs) a.insert(a.end(), {"-o", o});
  a.insert(a.end(), {"--steps",     j.steps,
                     "--view",      j.view,
                     "--backend",   j.backend,
                     "--gl",        j.gl,
                     "--quality",   j.quality,
                     "--theme",     j.theme,
                     "--diff",      j.diff,
                     "--diff-mode", j.diff_mode,
                     "--metric",    j.convention,
                     "--palette",   j.palette,
                     "--dpi",       exact(j.dpi),
                     "--width",     exact(j.width_in),
                     "--font-size", exact(j.font_size),
                     "--aspect",    exact(j.aspect)});
  if (!j.title.empty()) a.insert(a.end(), {"--title", j.title});
  if (j.no_crop) a.push_back("--no-crop");
  if (j.no_trajectories) a.push_back("--no-trajectories");
  return a;
}

}  // namespace occ::views
