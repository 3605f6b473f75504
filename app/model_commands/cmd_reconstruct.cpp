// occ reconstruct: occupancy -> tokens -> occupancy through the trained tokenizer, written as
// labels.npz so that `occ eval --recon` and the diff renderer treat it like any prediction.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "analysis/occupancy_metrics.h"
#include "app/commands.h"
#include "model/token_io.h"
#include "model/tokenizer.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct ReconstructArgs {
  std::string input, out, weights, split = "val";
  bool quiet = false;
  std::optional<float> occupied_margin, class_prior_correction;
};

// The reconstruction keeps the input's masks so Occ3D-convention scoring can use them.
OccupancyGrid with_masks(OccupancyGrid recon, const OccupancyGrid& gt) {
  recon.mask_lidar = gt.mask_lidar;
  recon.mask_camera = gt.mask_camera;
  return recon;
}

void print_scores(const OccupancyMetrics& m, const char* what) {
  const StepScores s = m.scores(0);
  std::printf("%s: recon mIoU %.2f, IoU %.2f over %llu frame(s) (%s)\n", what, 100 * s.miou, 100 * s.iou,
              static_cast<unsigned long long>(s.frames), std::string(convention_name(m.convention())).c_str());
}

void run_reconstruct(const ReconstructArgs& args) {
  const fs::path weights = args.weights.empty() ? model::default_tokenizer_weights() : fs::path(args.weights);
  model::SceneTokenizer tok = model::SceneTokenizer::load(weights);
  if (args.occupied_margin || args.class_prior_correction) {
    model::DecisionRule rule = tok.config().decision_rule();
    if (args.occupied_margin) rule.occupied_margin = *args.occupied_margin;
    if (args.class_prior_correction) rule.class_prior_correction = *args.class_prior_correction;
    tok.set_decision_rule(rule);
  }
  const fs::path in = args.input;
  if (!fs::is_directory(in)) {
    if (in.extension() == ".npy") {  // a token grid from occ tokenize
      write_labels_npz(args.out, tok.decode(model::read_token_npy(in)));
      std::printf("decoded %s -> %s\n", in.string().c_str(), args.out.c_str());
      return;
    }
    const OccupancyGrid gt = read_labels_npz(in);
    const OccupancyGrid recon = with_masks(tok.reconstruct(gt), gt);
    write_labels_npz(args.out, recon);
    OccupancyMetrics m = OccupancyMetrics::reconstruction(MetricConvention::OccWorld);
    m.add(0, recon, gt, in.string());
    std::printf("%s -> %s\n", in.string().c_str(), args.out.c_str());
    print_scores(m, "all voxels");
    if (gt.has_camera_mask()) {
      OccupancyMetrics m3 = OccupancyMetrics::reconstruction(MetricConvention::Occ3D);
      m3.add(0, recon, gt, in.string());
      print_scores(m3, "camera-visible voxels");
    }
    return;
  }
  // A dataset split -> <out>/<scene>/<token>/labels.npz (the layout occ eval --recon reads).
  const Dataset ds = read_dataset(in);
  const auto scenes = ds.split(args.split);
  size_t total = 0, done = 0;
  for (const Scene* s : scenes) total += s->frames.size();
  OccupancyMetrics m = OccupancyMetrics::reconstruction(MetricConvention::OccWorld);
  // A redrawn progress line only on a terminal; logs get the summary lines.
  const bool show_progress = !args.quiet && isatty(fileno(stderr));
  const auto start = std::chrono::steady_clock::now();
  for (const Scene* s : scenes)
    for (const Frame& f : s->frames) {
      const fs::path src = frame_labels_path(in, *s, f);
      const OccupancyGrid gt = read_labels_npz(src);
      const OccupancyGrid recon = with_masks(tok.reconstruct(gt), gt);
      write_labels_npz(fs::path(args.out) / s->name / f.token / "labels.npz", recon);
      m.add(0, recon, gt, src.string());
      ++done;
      if (show_progress) {
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double fps = t > 0 ? done / t : 0;
        const StepScores sc = m.scores(0);
        std::fprintf(stderr, "\rreconstructing %zu/%zu frames, %.1f frames/s, ETA %.0f s, running mIoU %.1f IoU %.1f ",
                     done, total, fps, fps > 0 ? (total - done) / fps : 0.0, 100 * sc.miou, 100 * sc.iou);
      }
    }
  if (show_progress) std::fputc('\n', stderr);
  std::printf("wrote %zu reconstructions to %s\n", done, args.out.c_str());
  print_scores(m, ("split " + args.split).c_str());
  std::printf("score them with: occ eval --data %s --recon %s --split %s\n", in.string().c_str(), args.out.c_str(),
              args.split.c_str());
}

}  // namespace

void add_reconstruct_command(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* cmd = app.add_subcommand(
      "reconstruct", "Encode and decode occupancy through the tokenizer (or decode a token .npy) into labels.npz");
  cmd->add_option("input", args->input, "A labels.npz frame, a token grid .npy (from occ tokenize), or a dataset root")
      ->required();
  cmd->add_option("--out,-o", args->out,
                  "Frame/.npy: the labels.npz to write. Dataset: a folder for <scene>/<token>/labels.npz (occ eval --recon)")
      ->required();
  cmd->add_option("--weights,-w", args->weights,
                  "Tokenizer weights (default: the shipped " + model::default_tokenizer_weights().string() + ")");
  cmd->add_option("--split", args->split, "Dataset: the split to reconstruct")->capture_default_str();
  cmd->add_option("--occupied-margin", args->occupied_margin,
                  "Voxel-head threshold on logit(occupied) - logit(free), instead of the weights' own (config "
                  "occupied_margin; 0 = argmax); occ train thresholds tunes it");
  cmd->add_option("--class-prior-correction", args->class_prior_correction,
                  "Class scores logit - this x ln(class weight), instead of the weights' own (config "
                  "class_prior_correction); occ train thresholds tunes it");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress line");
  cmd->callback([args] { run_reconstruct(*args); });
}

}  // namespace occ::app
