// occ train margin: tunes the tokenizer's voxel-head threshold (config occupied_margin) on
// held-out scenes and writes weights that carry it. Training fixes how sure the voxel head is,
// not where "occupied" should start: the best trade between missed and invented voxels is a
// property of the metric, found here by a sweep (one encode + decode per frame, every threshold
// scored from it).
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

struct TrainMarginArgs {
  std::string dataset, split = "val", weights, out, objective = "miou";
  float from = -2.f, to = 2.f, step = 0.25f;
  bool quiet = false;
};

std::vector<float> candidate_margins(const TrainMarginArgs& a) {
  if (!(a.step > 0) || !(a.to >= a.from))
    throw Error("train margin", "need --from <= --to and --step > 0");
  std::vector<float> m;
  for (int i = 0;; ++i) {
    const float v = a.from + float(i) * a.step;
    if (v > a.to + 1e-6f * a.step) break;
    m.push_back(v);
  }
  if (m.size() > 200) throw Error("train margin", "more than 200 thresholds; use a coarser --step");
  return m;
}

void run_train_margin(const TrainMarginArgs& a) {
  const fs::path weights = a.weights.empty() ? model::default_tokenizer_weights() : fs::path(a.weights);
  if (fs::exists(a.out) && fs::equivalent(a.out, weights))
    throw Error(a.out, "the output would overwrite the input weights; write elsewhere and copy");
  model::SceneTokenizer tok = model::SceneTokenizer::load(weights);
  const std::vector<float> margins = candidate_margins(a);

  // Step 1: every frame of the split, reconstructed once and scored at each threshold.
  const Dataset ds = read_dataset(a.dataset);
  const auto scenes = ds.split(a.split);
  size_t total = 0, done = 0;
  for (const Scene* s : scenes) total += s->frames.size();
  if (total == 0) throw Error(a.dataset, "split \"" + a.split + "\" has no frames");
  std::vector<OccupancyMetrics> metrics(margins.size(), OccupancyMetrics::reconstruction(MetricConvention::OccWorld));
  const ProgressFn progress = progress_printer("scoring thresholds on", a.quiet);
  for (const Scene* s : scenes)
    for (const Frame& f : s->frames) {
      const fs::path src = frame_labels_path(a.dataset, *s, f);
      const OccupancyGrid gt = read_labels_npz(src);
      const std::vector<OccupancyGrid> recon = tok.reconstruct_at_margins(gt, margins);
      for (size_t i = 0; i < margins.size(); ++i) metrics[i].add(0, recon[i], gt, src.string());
      if (progress) progress(++done, total, s->name);
    }

  // Step 2: the best threshold by the objective; the table shows what it traded.
  const float before = tok.config().occupied_margin;
  size_t best = 0;
  double best_value = -1;
  std::printf("%8s  %6s  %6s\n", "margin", "mIoU", "IoU");
  for (size_t i = 0; i < margins.size(); ++i) {
    const StepScores sc = metrics[i].scores(0);
    const double value = a.objective == "iou" ? sc.iou : a.objective == "sum" ? sc.miou + sc.iou : sc.miou;
    if (value > best_value) best_value = value, best = i;
    std::printf("%8.2f  %6.2f  %6.2f\n", margins[i], 100 * sc.miou, 100 * sc.iou);
  }
  const StepScores chosen = metrics[best].scores(0);
  std::printf("best by %s: margin %.2f (mIoU %.2f, IoU %.2f over %zu frames of %s:%s); the weights had %.2f\n",
              a.objective.c_str(), margins[best], 100 * chosen.miou, 100 * chosen.iou, total, a.dataset.c_str(),
              a.split.c_str(), before);
  if (best == 0 || best + 1 == margins.size())
    std::printf("note: the best threshold is at the end of the sweep; widen --from/--to\n");

  // Step 3: the same weights with the tuned threshold in their config.
  tok.set_occupied_margin(margins[best]);
  char value[32];
  std::snprintf(value, sizeof value, "%.6g", 100 * chosen.miou);
  tok.save(a.out, {{"occupied_margin_tuned_on", a.dataset + ":" + a.split + " (" + std::to_string(total) + " frames)"},
                   {"occupied_margin_objective", a.objective},
                   {"occupied_margin_miou", value}});
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void add_train_margin_command(CLI::App& train) {
  auto a = std::make_shared<TrainMarginArgs>();
  CLI::App* cmd = train.add_subcommand(
      "margin", "Tune the tokenizer's voxel-head threshold (occupied_margin) on held-out scenes; writes new weights");
  cmd->add_option("dataset", a->dataset, "Dataset root with the held-out scenes")->required();
  cmd->add_option("--split", a->split, "Split to tune on (not the one you report)")->capture_default_str();
  cmd->add_option("--weights,-w", a->weights, "Tokenizer weights [default: the shipped default]");
  cmd->add_option("--out,-o", a->out, "Weights to write, with the tuned occupied_margin")->required();
  cmd->add_option("--from", a->from, "Lowest threshold on logit(occupied) - logit(free)")->capture_default_str();
  cmd->add_option("--to", a->to, "Highest threshold")->capture_default_str();
  cmd->add_option("--step", a->step, "Spacing of the thresholds")->capture_default_str();
  cmd->add_option("--objective", a->objective, "What to maximise: miou, iou or sum")
      ->check(CLI::IsMember({"miou", "iou", "sum"}))
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", a->quiet, "No progress line");
  cmd->callback([a] { run_train_margin(*a); });
}

}  // namespace occ::app
