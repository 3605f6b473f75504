// occ train thresholds: tunes the tokenizer's decision rule on held-out scenes and writes weights
// that carry it. Training fixes how sure the heads are, not where "occupied" should start
// (occupied_margin) nor how much of the class prior that weighted CE adds should stay
// (class_prior_correction); the best trade between missed and invented voxels is a property of
// the metric, found here by a sweep: one encode + decode per frame, every rule scored from it.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "analysis/occupancy_metrics.h"
#include "app/commands.h"
#include "app/progress.h"
#include "model/tokenizer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct TrainThresholdsArgs {
  std::string dataset, split = "val", weights, out, objective = "miou";
  float from = -2.f, to = 2.f, step = 0.25f;
  std::vector<float> corrections;  // empty: 0, 0.25, ..., 1 with class weights, else 0
  bool quiet = false;
};

std::vector<model::DecisionRule> candidate_rules(const TrainThresholdsArgs& a, const model::TokenizerConfig& c) {
  if (!(a.step > 0) || !(a.to >= a.from)) throw Error("train thresholds", "need --from <= --to and --step > 0");
  std::vector<float> margins;
  for (int i = 0;; ++i) {
    const float v = a.from + float(i) * a.step;
    if (v > a.to + 1e-6f * a.step) break;
    margins.push_back(v);
  }
  std::vector<float> corrections = a.corrections;
  if (corrections.empty())
    corrections = c.sem_class_weights.empty() ? std::vector<float>{0.f} : std::vector<float>{0.f, 0.25f, 0.5f, 0.75f, 1.f};
  std::vector<model::DecisionRule> rules;
  for (float tau : corrections)
    for (float m : margins) rules.push_back({m, tau});
  if (rules.size() > 400) throw Error("train thresholds", "more than 400 rules; use a coarser --step or fewer corrections");
  return rules;
}

void run_train_thresholds(const TrainThresholdsArgs& a) {
  const fs::path weights = a.weights.empty() ? model::default_tokenizer_weights() : fs::path(a.weights);
  if (fs::exists(a.out) && fs::equivalent(a.out, weights))
    throw Error(a.out, "the output would overwrite the input weights; write elsewhere and copy");
  model::SceneTokenizer tok = model::SceneTokenizer::load(weights);
  const std::vector<model::DecisionRule> rules = candidate_rules(a, tok.config());

  // Step 1: every frame of the split, reconstructed once and scored under each rule.
  const Dataset ds = read_dataset(a.dataset);
  const auto scenes = ds.split(a.split);
  size_t total = 0, done = 0;
  for (const Scene* s : scenes) total += s->frames.size();
  if (total == 0) throw Error(a.dataset, "split \"" + a.split + "\" has no frames");
  std::vector<OccupancyMetrics> metrics(rules.size(), OccupancyMetrics::reconstruction(MetricConvention::OccWorld));
  const ProgressFn progress = progress_printer("scoring decision rules on", a.quiet);
  for (const Scene* s : scenes)
    for (const Frame& f : s->frames) {
      const fs::path src = frame_labels_path(a.dataset, *s, f);
      const OccupancyGrid gt = read_labels_npz(src);
      const std::vector<OccupancyGrid> recon = tok.reconstruct_under(gt, rules);
      for (size_t i = 0; i < rules.size(); ++i) metrics[i].add(0, recon[i], gt, src.string());
      if (progress) progress(++done, total, s->name);
    }

  // Step 2: the best rule by the objective; the table shows what it traded.
  const model::DecisionRule before = tok.config().decision_rule();
  size_t best = 0;
  double best_value = -1;
  std::printf("%8s  %10s  %6s  %6s\n", "margin", "correction", "mIoU", "IoU");
  for (size_t i = 0; i < rules.size(); ++i) {
    const StepScores sc = metrics[i].scores(0);
    const double value = a.objective == "iou" ? sc.iou : a.objective == "sum" ? sc.miou + sc.iou : sc.miou;
    if (value > best_value) best_value = value, best = i;
    std::printf("%8.2f  %10.2f  %6.2f  %6.2f\n", rules[i].occupied_margin, rules[i].class_prior_correction,
                100 * sc.miou, 100 * sc.iou);
  }
  const model::DecisionRule chosen = rules[best];
  const StepScores sc = metrics[best].scores(0);
  std::printf("best by %s: margin %.2f, correction %.2f (mIoU %.2f, IoU %.2f over %zu frames of %s:%s); "
              "the weights had %.2f, %.2f\n",
              a.objective.c_str(), chosen.occupied_margin, chosen.class_prior_correction, 100 * sc.miou, 100 * sc.iou,
              total, a.dataset.c_str(), a.split.c_str(), before.occupied_margin, before.class_prior_correction);
  if (chosen.occupied_margin <= a.from || chosen.occupied_margin + a.step > a.to + 1e-6f * a.step)
    std::printf("note: the best margin is at an end of the sweep; widen --from/--to\n");

  // Step 3: the same weights with the tuned rule in their config.
  tok.set_decision_rule(chosen);
  char value[32];
  std::snprintf(value, sizeof value, "%.6g", 100 * sc.miou);
  tok.save(a.out, {{"decision_rule_tuned_on", a.dataset + ":" + a.split + " (" + std::to_string(total) + " frames)"},
                   {"decision_rule_objective", a.objective},
                   {"decision_rule_miou", value}});
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void add_train_thresholds_command(CLI::App& train) {
  auto a = std::make_shared<TrainThresholdsArgs>();
  CLI::App* cmd = train.add_subcommand(
      "thresholds",
      "Tune the tokenizer's decision rule (occupied_margin, class_prior_correction) on held-out scenes; writes new weights");
  cmd->add_option("dataset", a->dataset, "Dataset root with the held-out scenes")->required();
  cmd->add_option("--split", a->split, "Split to tune on (not the one you report)")->capture_default_str();
  cmd->add_option("--weights,-w", a->weights, "Tokenizer weights [default: the shipped default]");
  cmd->add_option("--out,-o", a->out, "Weights to write, with the tuned rule")->required();
  cmd->add_option("--from", a->from, "Lowest voxel-head threshold on logit(occupied) - logit(free)")->capture_default_str();
  cmd->add_option("--to", a->to, "Highest threshold")->capture_default_str();
  cmd->add_option("--step", a->step, "Spacing of the thresholds")->capture_default_str();
  cmd->add_option("--corrections", a->corrections,
                  "Class-prior corrections to try, e.g. 0,0.5,1 [default: 0,0.25,...,1 for weights trained with "
                  "class weights, else 0]")
      ->delimiter(',');
  cmd->add_option("--objective", a->objective, "What to maximise: miou, iou or sum")
      ->check(CLI::IsMember({"miou", "iou", "sum"}))
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", a->quiet, "No progress line");
  cmd->callback([a] { run_train_thresholds(*a); });
}

}  // namespace occ::app
