// Evaluation reports in the layout of the paper's tables (forecasting: mIoU / IoU at 1 s, 2 s,
// 3 s and Avg with the tokenizer's reconstruction; planning: L2 and collision at 1 s, 2 s, 3 s and
// Avg; NuScenes-QA per type and hop): plain text for the terminal, JSON, CSV, Markdown and LaTeX.
// Every report names the metric and planning conventions it used.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/evaluate.h"
#include "analysis/occupancy_metrics.h"
#include "analysis/planning_metrics.h"
#include "analysis/qa_metrics.h"

namespace occ {

struct EvalReport {
  std::string method;        // row label in the tables
  std::string dataset;       // dataset root
  std::string forecast_dir;  // empty when not evaluated
  std::string recon_dir;
  std::string qa_file;
  MetricConvention convention = MetricConvention::OccWorld;
  PlanningConvention planning_convention = PlanningConvention::AtTime;
  std::optional<ForecastEvaluation> forecast;
  std::optional<ReconstructionEvaluation> reconstruction;
  std::optional<QaAccuracy> qa;
};

// The 1 s / 2 s / 3 s / Avg columns of one per-step series (0-based steps; step 2k-1 is k s).
// Missing steps give NaN; Avg is the mean of the three.
struct HorizonColumns {
  double s1, s2, s3, avg;
};
HorizonColumns horizon_columns(const std::vector<double>& per_step);

std::string report_text(const EvalReport& r);
std::string report_json(const EvalReport& r);
std::string report_csv(const EvalReport& r);
std::string report_markdown(const EvalReport& r);
std::string report_latex(const EvalReport& r);

// Writes <out_dir>/<stem>.json, .csv, .md, .tex, each atomically; returns the paths written.
std::vector<std::filesystem::path> write_reports(const EvalReport& r,
                                                 const std::filesystem::path& out_dir,
                                                 std::string_view stem = "eval");

}  // namespace occ
