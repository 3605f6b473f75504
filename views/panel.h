// What one panel shows for one sample, for every view (occ figure's rows, occ video's panels,
// the studio's viewports): which grid it draws (the truth, a forecast step, or the forecast
// diffed against the truth), the ego paths over it, and the forecast's scores there. Captions
// are formatted from these by each layout (panel_text.h).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "exports/canvas.h"  // LegendItem
#include "render/render_scene.h"
#include "scenes/scene.h"
#include "views/path_overlay.h"

namespace occ::views {

enum class PanelKind { Truth, Forecast, Diff };

// Voxels a forecast gets wrong, by kind.
struct DiffCounts {
  uint64_t wrong = 0;           // occupied in both, classes differ
  uint64_t false_positive = 0;  // forecast occupied, truth free
  uint64_t false_negative = 0;  // truth occupied, forecast free
  uint64_t total() const { return wrong + false_positive + false_negative; }
};
DiffCounts count_diff(const OccupancyGrid& forecast, const OccupancyGrid& truth);

// The sample one panel shows.
struct PanelSample {
  const Scene* scene = nullptr;
  int shown = 0;                         // the scene frame shown
  const OccupancyGrid* truth = nullptr;  // its ground truth
  const Forecast* forecast = nullptr;    // forecast and diff panels: the forecast, if any
  int anchor = -1;                       // the forecast's last observed frame
  int step = -1;      // the forecast step shown (0-based: the grid of frame anchor + step + 1);
                      // -1: the frame is observed, so forecast panels show the truth
  std::string where;  // names the forecast in errors (its file)
};

// Where the true path drawn over a panel comes from: the shown frame's own future (videos: what
// lies ahead of the ego now), or the rest of the anchor's future from the step shown on
// (figures: the same span as the predicted path).
enum class TruthPathSource { ShownFrame, Anchor };

struct PanelStyle {
  bool paths = true;
  bool paths_on_diff = true;  // occ video draws them over diff panels too, figures do not
  TruthPathSource truth_source = TruthPathSource::ShownFrame;
  PathLook truth{TrajectoryStyle::Solid, 0.18f};             // over the truth
  PathLook truth_reference{TrajectoryStyle::Dashed, 0.13f};  // over a forecast
  PathLook predicted{TrajectoryStyle::Solid, 0.18f};
  MetricConvention convention = MetricConvention::OccWorld;
};

struct PanelView {
  RenderScene scene;  // the base scene with the grid (and, for diffs, truth) and paths set
  // A forecast step against its truth (forecast and diff panels showing a step).
  std::optional<StepScores> scores;
  DiffCounts diff;  // diff panels showing a step
};

// Throws occ::Error naming sample.where when the forecast's grid differs from the truth's.
PanelView make_panel(PanelKind kind, const PanelSample& sample, const RenderScene& base,
                     const PanelStyle& style);

// Draws the given classes as free space in the scene's grid and truth (the views' class
// visibility toggles, occ render --hide).
void hide_classes(RenderScene& scene, const std::vector<int>& classes);

// The legend under a set of panels: the classes present, the diff colours when a diff is shown,
// and the path swatches (none where the label is empty).
struct LegendRequest {
  std::vector<ClassHistogram> histograms;
  Palette palette = Palette::OccWorld;
  bool diff = false;
  std::string truth_path_label;      // e.g. "true ego path"
  std::string predicted_path_label;  // e.g. "predicted"
};
std::vector<LegendItem> panel_legend(const LegendRequest& request);

}  // namespace occ::views
