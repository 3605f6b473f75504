// occ plot: metric plots from `occ eval` JSON reports (one report per forecaster): mIoU and IoU
// over the horizon and per-class IoU bars, as SVG / PDF / PNG.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "exports/page.h"
#include "exports/plots.h"
#include "scenes/atomic_file.h"
#include "scenes/classes.h"
#include "scenes/error.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

struct PlotArgs {
  std::vector<std::string> evals, labels, outputs;
  std::string class_time = "1.0";
  std::string theme = "light";
  std::string title = "Forecasting on the validation split";
  double dpi = 300;
  double width_in = 0;
  double font_size = 8;
};

// The fields of an `occ eval` report the plots need (keys documented in docs/ANALYSIS.md).
struct EvalSeries {
  std::string method;
  std::string convention;     // "occworld" / "occ3d"
  std::string description;    // convention_description
  std::vector<double> seconds, miou, iou;
  std::vector<std::vector<double>> class_iou;  // [step][class 0..16]
};

double number_or_nan(const json& v) { return v.is_number() ? v.get<double>() : kNaN; }

EvalSeries read_eval(const fs::path& path) {
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::exception& e) {
    throw Error(path.string(), std::string("not valid JSON: ") + e.what());
  }
  EvalSeries s;
  try {
    s.method = j.value("method", path.stem().string());
    if (j.contains("convention")) {
      s.convention = j["convention"].value("occupancy", "");
      s.description = j["convention"].value("occupancy_description", "");
    }
    if (!j.contains("forecast") || !j["forecast"].contains("steps"))
      throw Error(path.string(), "has no forecast.steps (is it an `occ eval --forecast` report?)");
    for (const json& step : j["forecast"]["steps"]) {
      s.seconds.push_back(step.at("time_s").get<double>());
      s.miou.push_back(number_or_nan(step.at("miou")));
      s.iou.push_back(number_or_nan(step.at("iou")));
      std::vector<double> cls(kNumSemanticClasses, kNaN);
      if (step.contains("class_iou"))
        for (int c = 0; c < kNumSemanticClasses; ++c) {
          std::string name(class_name(c));
          if (step["class_iou"].contains(name)) cls[size_t(c)] = number_or_nan(step["class_iou"][name]);
        }
      s.class_iou.push_back(cls);
    }
  } catch (const json::exception& e) {
    throw Error(path.string(), std::string("unexpected report layout: ") + e.what());
  }
  if (s.seconds.empty()) throw Error(path.string(), "forecast.steps is empty");
  return s;
}

// Per-class IoU at `when` ("1.0", "2.0", ... or "avg" = mean of 1, 2 and 3 s).
std::vector<double> classes_at(const EvalSeries& s, const std::string& when, const std::string& where) {
  auto at = [&](double t) -> const std::vector<double>& {
    for (size_t i = 0; i < s.seconds.size(); ++i)
      if (std::abs(s.seconds[i] - t) < 1e-6) return s.class_iou[i];
    throw Error(where, "no step at " + std::to_string(t) + " s");
  };
  if (when == "avg") {
    std::vector<double> out(kNumSemanticClasses, 0.0);
    for (double t : {1.0, 2.0, 3.0})
      for (int c = 0; c < kNumSemanticClasses; ++c) out[size_t(c)] += at(t)[size_t(c)] / 3.0;
    return out;
  }
  double t = 0;
  try {
    t = std::stod(when);
  } catch (const std::exception&) {
    throw Error("--class-time", "expected seconds (e.g. 1.0) or avg, got '" + when + "'");
  }
  return at(t);
}

void run_plot(const PlotArgs& a) {
  for (const auto& o : a.outputs) {
    page_format_for_path(o);
    AtomicFile probe(o);  // fails now, naming the path, if its folder cannot be made
  }
  if (!a.labels.empty() && a.labels.size() != a.evals.size())
    throw Error("--label", std::to_string(a.labels.size()) + " labels for " + std::to_string(a.evals.size()) + " reports");
  if (a.theme != "light" && a.theme != "dark") throw Error("--theme", "expected light or dark");

  std::vector<EvalSeries> series;
  for (const auto& e : a.evals) series.push_back(read_eval(e));
  for (size_t i = 1; i < series.size(); ++i) {
    if (series[i].convention != series[0].convention)
      throw Error(a.evals[i], "uses the " + series[i].convention + " convention, " + a.evals[0] + " the " +
                                  series[0].convention + " one: numbers of different conventions don't compare");
    if (series[i].seconds != series[0].seconds)
      throw Error(a.evals[i], "has other horizon steps than " + a.evals[0]);
  }

  MetricPlots plots;
  plots.title = a.title;
  plots.subtitle = series[0].description.empty() ? "" : series[0].description;
  plots.miou.title = "mIoU over horizon";
  plots.miou.y_label = "mIoU (%)";
  plots.iou.title = "IoU over horizon";
  plots.iou.y_label = "IoU (%)";
  plots.miou.seconds = plots.iou.seconds = series[0].seconds;
  std::string when = a.class_time;
  plots.classes.title = when == "avg" ? "Per-class IoU, mean of 1, 2 and 3 s" : "Per-class IoU at " + when + " s";
  for (int c = 0; c < kNumSemanticClasses; ++c) plots.classes.class_ids.push_back(c);
  for (size_t i = 0; i < series.size(); ++i) {
    std::string label = a.labels.empty() ? series[i].method : a.labels[i];
    plots.miou.series.push_back({label, series[i].miou});
    plots.iou.series.push_back({label, series[i].iou});
    plots.classes.methods.push_back(label);
    plots.classes.iou.push_back(classes_at(series[i], when, a.evals[i]));
  }
  PlotStyle style;
  style.theme = a.theme == "dark" ? PlotTheme::Dark : PlotTheme::Light;
  style.dpi = a.dpi;
  style.font_size = a.font_size;
  style.width_pt = a.width_in * 72.0;
  for (const auto& o : a.outputs) {
    write_metric_plots(o, plots, style);
    std::printf("wrote %s\n", o.c_str());
  }
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plot",
      "Metric plots from `occ eval` JSON reports, one per forecaster: mIoU and IoU over the horizon and "
      "per-class IoU bars, as vector SVG/PDF or PNG. Reports must share the metric convention.");
  cmd->add_option("--eval,-e", a->evals, "an `occ eval` JSON report (repeat for several forecasters)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--label", a->labels, "legend label per --eval (default: the report's method)");
  cmd->add_option("-o,--output", a->outputs, "output file(s): .svg, .pdf or .png (repeat to write several)")
      ->required();
  cmd->add_option("--class-time", a->class_time, "horizon of the per-class bars in seconds, or avg (1, 2, 3 s)")
      ->capture_default_str();
  cmd->add_option("--theme", a->theme, "light or dark")->capture_default_str();
  cmd->add_option("--title", a->title, "figure title")->capture_default_str();
  cmd->add_option("--dpi", a->dpi, "PNG resolution")->capture_default_str()->check(CLI::Range(30.0, 1200.0));
  cmd->add_option("--width", a->width_in, "page width in inches (0 = 7 in)")->check(CLI::Range(0.0, 40.0));
  cmd->add_option("--font-size", a->font_size, "base font size in points")->capture_default_str()->check(CLI::Range(4.0, 24.0));
  cmd->callback([a] { run_plot(*a); });
}

}  // namespace occ::app
