// occ train tokenizer: trains the scene tokenizer on a dataset split (see docs/MODEL.md).
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/model_commands/train_console.h"
#include "model/train_tokenizer.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct TrainTokenizerArgs {
  std::string dataset;
  std::string train_split = "train", val_split = "val";
  model::TrainTokenizerOptions options;
  bool quiet = false;
};

void run_train_tokenizer(TrainTokenizerArgs& args) {
  if (args.options.out.empty()) throw Error("train tokenizer", "--out is required");
  const fs::path out = args.options.out;
  if (!args.options.resume && fs::exists(model::checkpoint_path(out)))
    throw Error(out.string(),
                "already holds a checkpoint; pass --resume to continue it or choose another --out");
  const model::FrameSource train = model::dataset_frames(args.dataset, args.train_split);
  model::FrameSource val;
  if (!args.val_split.empty() && args.options.val_every > 0)
    val = model::dataset_frames(args.dataset, args.val_split);

  TrainConsole console(out, args.quiet);
  auto say = [&](const std::string& line) { console.say(line); };
  model::TrainCallbacks cb;
  cb.on_message = say;
  cb.should_stop = [&] { return console.stop_requested(); };
  cb.on_step = [&](const model::TrainProgress& p) {
    char line[320];
    std::snprintf(
        line, sizeof line,
        "step %d/%d  loss %.3f (geo ce %.3f lov %.3f | sem ce %.3f lov %.3f | emb %.4f)  lr %.2e  "
        "codes %.0f%% ppl %.0f  %.2f steps/s  ETA %s",
        p.step, p.steps, p.loss, p.ce_geo, p.lovasz_geo, p.ce_sem, p.lovasz_sem, p.embed, p.lr,
        100 * p.usage, p.perplexity, p.steps_per_s, format_duration(p.eta_s).c_str());
    console.progress(line, p.step, p.steps);
  };
  cb.on_validation = [&](const model::ValidationResult& v) {
    char line[200];
    std::snprintf(
        line, sizeof line,
        "validation at step %d: recon mIoU %.2f  IoU %.2f  codes used %.0f%%  (%d frames)", v.step,
        100 * v.miou, 100 * v.iou, 100 * v.usage, v.frames);
    say(line);
  };
  const std::string config = !args.options.config.empty() ? args.options.config
                             : args.options.resume        ? "of the checkpoint"
                                                          : "default";
  say("training tokenizer (config " + config + ") on " + train.name + " (" +
      std::to_string(train.count) + " frames), " + std::to_string(args.options.steps) +
      " steps of batch " + std::to_string(args.options.batch) + " -> " + out.string());
  const model::TrainResult r = model::train_tokenizer(args.options, train, val, cb);
  std::printf("trained %d steps in %s (%lld parameters); inference weights (fp16): %s\n",
              r.steps_done, format_duration(r.seconds).c_str(),
              static_cast<long long>(r.parameters), r.weights.string().c_str());
  if (r.validation.frames > 0)
    std::printf("last validation: recon mIoU %.2f, IoU %.2f on %d frames\n",
                100 * r.validation.miou, 100 * r.validation.iou, r.validation.frames);
}

}  // namespace

void add_train_command(CLI::App& app) {
  CLI::App* train = app.add_subcommand(
      "train", "Train a model stage (tokenizer; thresholds: tune its decision rule; world-model: stages 2 and 3)");
  train->require_subcommand(1);
  train->footer(
      "occ train text-tokenizer (SentencePiece on captions and questions) runs in occ itself, "
      "without this plugin: see occ train text-tokenizer --help.");

  auto args = std::make_shared<TrainTokenizerArgs>();
  auto& o = args->options;
  CLI::App* cmd = train->add_subcommand("tokenizer",
                                        "Train the scene tokenizer (sparse pillar encoder, Swin, "
                                        "VQ, voxel/class heads) on a dataset");
  cmd->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json and gts/)")
      ->required();
  cmd->add_option(
         "--out,-o", o.out,
         "Run folder: checkpoint.safetensors (+ .optim), tokenizer.safetensors (fp16), train.log")
      ->required();
  cmd->add_option("--config,-c", o.config,
                  "Shipped config name (default, paper, paper-qa) or a JSON file [default: "
                  "default]; with --resume, "
                  "only its loss weights are taken and the network must match the checkpoint's");
  cmd->add_option("--init", o.init,
                  "Fine-tune: start a new run (step 0, new optimiser) from these tokenizer "
                  "weights, e.g. model/weights/tokenizer-default.safetensors; not with --resume");
  add_train_loop_options(*cmd, o, "Frames per step");
  cmd->add_option("--val-frames", o.val_frames, "Validation frames, evenly spaced over the split")
      ->capture_default_str();
  cmd->add_option("--train-split", args->train_split, "Split to train on")->capture_default_str();
  cmd->add_option("--val-split", args->val_split,
                  "Split to validate on (recon mIoU / IoU, OccWorld convention)")
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "No progress on stderr (train.log still gets it)");
  cmd->callback([args] { run_train_tokenizer(*args); });
  add_train_thresholds_command(*train);
  add_train_world_model_command(*train);
}

}  // namespace occ::app
