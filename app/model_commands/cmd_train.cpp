// occ train tokenizer: trains the scene tokenizer on a dataset split (see docs/MODEL.md).
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/commands.h"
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

// Ctrl-C / SIGTERM: finish the current step, write a checkpoint, exit (resume later).
std::atomic<bool> g_stop_requested{false};
void request_stop(int) { g_stop_requested = true; }

std::string format_duration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  char buf[32];
  const int t = int(s + 0.5);
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", t / 3600, t / 60 % 60);
  else
    std::snprintf(buf, sizeof buf, "%dm%02ds", t / 60, t % 60);
  return buf;
}

void run_train_tokenizer(TrainTokenizerArgs& args) {
  if (args.options.out.empty()) throw Error("train tokenizer", "--out is required");
  const fs::path out = args.options.out;
  if (!args.options.resume && fs::exists(model::checkpoint_path(out)))
    throw Error(out.string(), "already holds a checkpoint; pass --resume to continue it or choose another --out");
  const model::FrameSource train = model::dataset_frames(args.dataset, args.train_split);
  model::FrameSource val;
  if (!args.val_split.empty() && args.options.val_every > 0) val = model::dataset_frames(args.dataset, args.val_split);

  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const bool tty = isatty(fileno(stderr));
  fs::create_directories(out);
  std::FILE* log = std::fopen((out / "train.log").string().c_str(), "a");

  model::TrainCallbacks cb;
  auto say = [&](const std::string& line) {
    if (!args.quiet) std::fprintf(stderr, "%s%s\n", tty ? "\r\033[K" : "", line.c_str());
    if (log) {
      std::fprintf(log, "%s\n", line.c_str());
      std::fflush(log);
    }
  };
  cb.on_message = say;
  cb.should_stop = [] { return g_stop_requested.load(); };
  cb.on_step = [&](const model::TrainProgress& p) {
    char line[320];
    std::snprintf(line, sizeof line,
                  "step %d/%d  loss %.3f (geo ce %.3f lov %.3f | sem ce %.3f lov %.3f | emb %.4f)  lr %.2e  "
                  "codes %.0f%% ppl %.0f  %.2f steps/s  ETA %s",
                  p.step, p.steps, p.loss, p.ce_geo, p.lovasz_geo, p.ce_sem, p.lovasz_sem, p.embed, p.lr,
                  100 * p.usage, p.perplexity, p.steps_per_s, format_duration(p.eta_s).c_str());
    if (!args.quiet) {
      if (tty)
        std::fprintf(stderr, "\r\033[K%s", line);
      else if (p.step % 10 == 0 || p.step == p.steps)
        std::fprintf(stderr, "%s\n", line);
    }
    if (log && (p.step % 10 == 0 || p.step == p.steps)) {
      std::fprintf(log, "%s\n", line);
      std::fflush(log);
    }
  };
  cb.on_validation = [&](const model::ValidationResult& v) {
    char line[200];
    std::snprintf(line, sizeof line, "validation at step %d: recon mIoU %.2f  IoU %.2f  codes used %.0f%%  (%d frames)",
                  v.step, 100 * v.miou, 100 * v.iou, 100 * v.usage, v.frames);
    say(line);
  };
  const std::string config = !args.options.config.empty() ? args.options.config
                             : args.options.resume          ? "of the checkpoint"
                                                            : "default";
  say("training tokenizer (config " + config + ") on " + train.name + " (" +
      std::to_string(train.count) + " frames), " + std::to_string(args.options.steps) + " steps of batch " +
      std::to_string(args.options.batch) + " -> " + out.string());
  const model::TrainResult r = model::train_tokenizer(args.options, train, val, cb);
  if (log) std::fclose(log);
  std::printf("trained %d steps in %s (%lld parameters); inference weights (fp16): %s\n", r.steps_done,
              format_duration(r.seconds).c_str(), static_cast<long long>(r.parameters), r.weights.string().c_str());
  if (r.validation.frames > 0)
    std::printf("last validation: recon mIoU %.2f, IoU %.2f on %d frames\n", 100 * r.validation.miou,
                100 * r.validation.iou, r.validation.frames);
}

}  // namespace

void add_train_command(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train a model stage (tokenizer; thresholds: tune its decision rule)");
  train->require_subcommand(1);

  auto args = std::make_shared<TrainTokenizerArgs>();
  auto& o = args->options;
  CLI::App* cmd = train->add_subcommand(
      "tokenizer", "Train the scene tokenizer (sparse pillar encoder, Swin, VQ, voxel/class heads) on a dataset");
  cmd->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json and gts/)")->required();
  cmd->add_option("--out,-o", o.out, "Run folder: checkpoint.safetensors (+ .optim), tokenizer.safetensors (fp16), train.log")
      ->required();
  cmd->add_option("--config,-c", o.config,
                  "Shipped config name (default, paper, paper-qa) or a JSON file [default: default]; with --resume, "
                  "only its loss weights are taken and the network must match the checkpoint's");
  cmd->add_option("--steps", o.steps, "Optimizer steps in total (a resumed run continues to this)")->capture_default_str();
  cmd->add_option("--batch,-b", o.batch, "Frames per step")->capture_default_str();
  cmd->add_option("--lr", o.lr, "Peak AdamW learning rate (the paper's is 1e-4)")->capture_default_str();
  cmd->add_option("--warmup", o.warmup, "Linear warm-up steps before the cosine decay")->capture_default_str();
  cmd->add_option("--min-lr-ratio", o.min_lr_ratio, "Cosine decays to lr x this")->capture_default_str();
  cmd->add_option("--weight-decay", o.weight_decay, "AdamW decoupled weight decay")->capture_default_str();
  cmd->add_option("--grad-clip", o.grad_clip, "Max global gradient norm (0 = off)")->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed of the initialisation, data order and codebook revivals")->capture_default_str();
  cmd->add_flag("--deterministic", o.deterministic, "Use torch's deterministic algorithms only");
  cmd->add_flag("--bf16", o.bf16, "bf16 autocast on the CPU (AVX-512 BF16); weights and gradients stay fp32");
  cmd->add_flag("--resume", o.resume, "Continue the run in --out from its last checkpoint (same results as uninterrupted)");
  cmd->add_option("--checkpoint-every", o.checkpoint_every, "Steps between checkpoints")->capture_default_str();
  cmd->add_option("--val-every", o.val_every, "Steps between validations (0 = never)")->capture_default_str();
  cmd->add_option("--val-frames", o.val_frames, "Validation frames, evenly spaced over the split")->capture_default_str();
  cmd->add_option("--train-split", args->train_split, "Split to train on")->capture_default_str();
  cmd->add_option("--val-split", args->val_split, "Split to validate on (recon mIoU / IoU, OccWorld convention)")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "Intra-op threads (0 = all cores)")->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "No progress on stderr (train.log still gets it)");
  cmd->callback([args] { run_train_tokenizer(*args); });
  add_train_thresholds_command(*train);
}

}  // namespace occ::app
