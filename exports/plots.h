// Metric plots for papers, drawn with the Cairo canvas as vector SVG/PDF (or PNG at a chosen
// DPI): mIoU and IoU over the forecast horizon for several forecasters, and per-class IoU bars.
// Inputs are plain numbers in percent, so the analysis layer (or a JSON file) fills them in and
// exports stays independent of it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "exports/canvas.h"
#include "scenes/classes.h"

namespace occ {

// One forecaster's curve: values[i] at HorizonChart::seconds[i], in percent; NaN = not measured.
struct HorizonSeries {
  std::string label;
  std::vector<double> values;
};

struct HorizonChart {
  std::string title;                 // above the axes, e.g. "mIoU over horizon"
  std::string y_label = "mIoU (%)";  // drawn horizontally above the y axis
  std::string x_label = "horizon (s)";
  std::vector<double> seconds;  // x positions, e.g. 0.5, 1.0, ... 3.0
  std::vector<HorizonSeries> series;
};

// Per-class IoU of several forecasters: iou[m][i] = method m on class class_ids[i], percent
// (NaN = not scored, drawn as "n/a").
struct ClassIoUChart {
  std::string title;
  std::vector<int> class_ids;
  Palette palette = Palette::OccWorld;
  std::vector<std::string> methods;
  std::vector<std::vector<double>> iou;
};

// The combined figure: mIoU and IoU over the horizon side by side, per-class bars below.
struct MetricPlots {
  std::string title;     // figure title; empty = none
  std::string subtitle;  // e.g. the metric convention, in a smaller font under the title
  HorizonChart miou;
  HorizonChart iou;
  ClassIoUChart classes;  // left out when it has no classes or no methods
};

enum class PlotTheme { Light, Dark };

struct PlotStyle {
  PlotTheme theme = PlotTheme::Light;
  double font_size = 8;  // points; axis labels and ticks, titles are 1.2x
  double dpi = 300;      // PNG output only: pixels per inch
  double width_pt = 0;   // page width in points; 0 = the writer's default (single/double column)
};

// Throws occ::Error("plot", ...) for a chart whose sizes disagree or that has nothing to draw.
void validate(const HorizonChart& chart);
void validate(const ClassIoUChart& chart);

// Draw into a rectangle of a canvas (user units = points); used by the writers and by figures.
void draw_horizon_chart(Canvas& canvas, const Rect& area, const HorizonChart& chart,
                        const PlotStyle& style);
void draw_class_iou_chart(Canvas& canvas, const Rect& area, const ClassIoUChart& chart,
                          const PlotStyle& style);
// Height the per-class chart needs at a given width (it grows with classes and methods).
double class_iou_chart_height(const ClassIoUChart& chart, const PlotStyle& style);

// Files: the extension picks SVG, PDF or PNG. Atomic; errors name the path.
void write_horizon_chart(const std::filesystem::path& path, const HorizonChart& chart,
                         const PlotStyle& style = {});
void write_class_iou_chart(const std::filesystem::path& path, const ClassIoUChart& chart,
                           const PlotStyle& style = {});
void write_metric_plots(const std::filesystem::path& path, const MetricPlots& plots,
                        const PlotStyle& style = {});

}  // namespace occ
