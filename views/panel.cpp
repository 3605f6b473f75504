#include "views/panel.h"

#include <algorithm>
#include <array>

#include "render/renderer.h"  // kPixel* diff labels
#include "render/scene_geometry.h"
#include "scenes/error.h"

namespace occ::views {

DiffCounts count_diff(const OccupancyGrid& forecast, const OccupancyGrid& truth) {
  DiffCounts d;
  const size_t n = std::min(forecast.semantics.size(), truth.semantics.size());
  for (size_t i = 0; i < n; ++i) {
    const uint8_t p = forecast.semantics[i], t = truth.semantics[i];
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

PanelView make_panel(PanelKind kind, const PanelSample& s, const RenderScene& base,
                     const PanelStyle& style) {
  PanelView v;
  v.scene = base;
  RenderScene& rs = v.scene;
  const OccupancyGrid& truth = *s.truth;
  auto add = [&](std::optional<TrajectoryOverlay> o) {
    if (o) rs.trajectories.push_back(std::move(*o));
  };
  // The true path over this panel, from where the ego is at the frame shown.
  auto truth_path_over = [&](const PathLook& look) {
    if (style.truth_source == TruthPathSource::ShownFrame || s.anchor < 0)
      add(truth_path(*s.scene, s.shown, s.shown, 0, look));
    else
      add(truth_path(*s.scene, s.anchor, s.shown, s.shown - s.anchor, look));
  };

  if (kind == PanelKind::Truth) {
    rs.grid = truth;
    if (style.paths) truth_path_over(style.truth);
    return v;
  }
  const bool paths = style.paths && (kind == PanelKind::Forecast || style.paths_on_diff);
  if (s.step < 0 || s.forecast == nullptr) {
    // Observed (before and at the anchor): the forecaster sees the truth; at the anchor its
    // predicted path starts.
    rs.grid = truth;
    if (kind == PanelKind::Diff) rs.truth = truth;
    if (paths) {
      truth_path_over(style.truth_reference);
      if (s.forecast != nullptr && s.shown == s.anchor)
        add(predicted_path(*s.scene, s.forecast->ego_trajectory, s.anchor, s.shown, 0,
                           style.predicted));
    }
    return v;
  }
  const OccupancyGrid& forecast = s.forecast->steps.at(size_t(s.step));
  if (forecast.spec != truth.spec)
    throw Error(s.where, "forecast grid differs from the ground truth's grid");
  OccupancyMetrics metrics(1, style.convention);
  metrics.add(0, forecast, truth, s.where);
  v.scores = metrics.scores(0);
  rs.grid = forecast;
  if (kind == PanelKind::Diff) {
    rs.truth = truth;
    v.diff = count_diff(forecast, truth);
  }
  if (paths) {
    truth_path_over(style.truth_reference);
    add(predicted_path(*s.scene, s.forecast->ego_trajectory, s.anchor, s.shown, s.step + 1,
                       style.predicted));
  }
  return v;
}

void hide_classes(RenderScene& scene, const std::vector<int>& classes) {
  if (classes.empty()) return;
  std::array<bool, 256> hidden{};
  for (int c : classes)
    if (c >= 0 && c < kNumSemanticClasses) hidden[size_t(c)] = true;
  auto apply = [&](OccupancyGrid& g) {
    for (uint8_t& v : g.semantics)
      if (hidden[v]) v = kFree;
  };
  apply(scene.grid);
  if (scene.truth) apply(*scene.truth);
}

std::vector<LegendItem> panel_legend(const LegendRequest& rq) {
  std::vector<LegendItem> legend = class_legend_items(classes_present(rq.histograms), rq.palette);
  if (rq.diff)
    for (auto [label, name] : {std::pair{kPixelWrongClass, "wrong class"},
                               std::pair{kPixelFalsePositive, "false positive"},
                               std::pair{kPixelFalseNegative, "false negative"}})
      legend.push_back({Color::from(diff_color(label)), name});
  if (!rq.truth_path_label.empty())
    legend.push_back({Color::from(kTruthPathColor), rq.truth_path_label, true, false});
  if (!rq.predicted_path_label.empty())
    legend.push_back({Color::from(kPredictedPathColor), rq.predicted_path_label, true, false});
  return legend;
}

}  // namespace occ::views
