// occ eval: forecasts (and/or tokenizer reconstructions, and/or NuScenes-QA answers) scored with
// the field's metrics; prints the paper-style tables and writes JSON, CSV, Markdown and LaTeX.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "analysis/evaluate.h"
#include "analysis/qa_metrics.h"
#include "analysis/report.h"
#include "app/commands.h"
#include "app/progress.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {

struct EvalArgs {
  std::string data;
  std::string forecast;
  std::string recon;
  std::string qa;
  std::string qa_answers;
  std::string split = "val";
  std::string convention = "occworld";
  std::string planning = "uniad";
  std::string out;
  std::string name;
  std::string method;
  int threads = 2;
  bool no_planning = false;
  bool quiet = false;
};


void run_eval(const EvalArgs& a) {
  if (a.forecast.empty() && a.recon.empty() && a.qa.empty())
    throw Error("occ eval",
                "nothing to evaluate: give --forecast DIR, --recon DIR and/or --qa FILE");
  if ((!a.forecast.empty() || !a.recon.empty()) && a.data.empty())
    throw Error("occ eval", "--forecast and --recon need --data DIR (the ground truth)");
  if (a.qa.empty() != a.qa_answers.empty())
    throw Error("occ eval", "--qa and --qa-answers go together");

  EvalReport report;
  const auto conv = parse_convention(a.convention);
  if (!conv)
    throw Error("--convention", "unknown convention '" + a.convention + "' (occworld or occ3d)");
  report.convention = *conv;
  const auto pconv = parse_planning_convention(a.planning);
  if (!pconv) throw Error("--planning", "unknown convention '" + a.planning + "' (uniad or stp3)");
  report.planning_convention = *pconv;
  report.dataset = a.data;

  EvalOptions opt;
  opt.convention = *conv;
  opt.split = a.split;
  opt.threads = a.threads;
  opt.planning = !a.no_planning;

  std::optional<Dataset> dataset;
  if (!a.data.empty() && (!a.forecast.empty() || !a.recon.empty())) dataset = read_dataset(a.data);
  if (!a.forecast.empty()) {
    opt.progress = progress_printer("eval", a.quiet);
    report.forecast = evaluate_forecasts(*dataset, a.forecast, opt);
    report.forecast_dir = a.forecast;
    report.method = report.forecast->manifest.method;
  }
  if (!a.recon.empty()) {
    opt.progress = progress_printer("recon", a.quiet);
    report.reconstruction = evaluate_reconstruction(*dataset, a.recon, opt);
    report.recon_dir = a.recon;
    if (report.method.empty()) report.method = "reconstruction";
  }
  if (!a.qa.empty()) {
    report.qa = score_qa(read_qa_questions(a.qa), read_qa_predictions(a.qa_answers));
    report.qa_file = a.qa_answers;
    if (report.method.empty()) report.method = "qa";
  }
  if (!a.method.empty()) report.method = a.method;

  std::printf("%s", report_text(report).c_str());
  std::string out = a.out;
  if (out.empty()) out = !a.forecast.empty() ? a.forecast : !a.recon.empty() ? a.recon : ".";
  const bool occupancy = report.forecast || report.reconstruction;
  const std::string stem = !a.name.empty() ? a.name
                           : occupancy     ? "eval-" + std::string(convention_name(*conv))
                                           : "eval-qa";
  const auto paths = write_reports(report, out, stem);
  std::printf("\nreports:");
  for (const auto& p : paths) std::printf(" %s", p.string().c_str());
  std::printf("\n");
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Score forecasts against ground truth with the field's exact metrics and write reports.\n"
      "Occupancy: mIoU (classes 0..16) and IoU (occupied vs free) per future step, counts\n"
      "accumulated over the whole split; columns 1s/2s/3s = steps 2/4/6, Avg = their mean.\n"
      "Planning: L2 and ST-P3 footprint collision rate (0.5 m BEV grid, GT-collision excluded),\n"
      "obstacles vehicles+pedestrians and vehicles only. Reconstruction (--recon) scores single\n"
      "frames; --qa scores NuScenes-QA answers per type and hop. See docs/ANALYSIS.md.\n"
      "Writes OUT/NAME.json, .csv, .md, .tex (default OUT = the forecast folder, NAME =\n"
      "eval-<convention>, or eval-qa for QA alone).");
  cmd->add_option("--data", args->data,
                  "dataset root with the ground truth (occ_infos.json, gts/)");
  cmd->add_option("--forecast,-f", args->forecast,
                  "forecast folder (forecast.json + <scene>/<token>/forecast.npz)");
  cmd->add_option("--recon", args->recon,
                  "reconstructions: <scene>/<token>/labels.npz per frame (occ reconstruct)");
  cmd->add_option("--qa", args->qa, "NuScenes-QA questions JSON with ground-truth answers");
  cmd->add_option("--qa-answers", args->qa_answers,
                  "predicted answers JSON ({\"predictions\": [{sample_token, question, answer}]})");
  cmd->add_option("--split", args->split, "split to evaluate")->capture_default_str();
  cmd->add_option("--convention", args->convention,
                  "occworld = no mask, absent class scores 1; occ3d = mask_camera, nanmean")
      ->capture_default_str();
  cmd->add_option("--planning", args->planning,
                  "uniad = L2/collision at t (OccWorld/OccLLaMA tables); stp3 = average up to t "
                  "(ST-P3, VAD)")
      ->capture_default_str();
  cmd->add_option("--out,-o", args->out, "folder for the report files");
  cmd->add_option("--name", args->name, "report file stem (default eval-<convention>)");
  cmd->add_option("--method", args->method,
                  "row label in the tables (default: the manifest's method)");
  cmd->add_option("--threads,-j", args->threads, "worker threads")->capture_default_str();
  cmd->add_flag("--no-planning", args->no_planning, "score occupancy only");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line");
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace occ::app
