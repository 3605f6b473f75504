#include "app/model_commands/train_console.h"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace occ::app {
namespace {
// The one process-wide flag a signal handler may set.
std::atomic<bool> g_stop_requested{false};
void request_stop(int) {
  g_stop_requested = true;
}
}  // namespace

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

TrainConsole::TrainConsole(const std::filesystem::path& run, bool quiet)
    : quiet_(quiet), tty_(isatty(fileno(stderr))) {
  std::filesystem::create_directories(run);
  log_ = std::fopen((run / "train.log").string().c_str(), "a");
  g_stop_requested = false;
  old_int_ = std::signal(SIGINT, request_stop);
  old_term_ = std::signal(SIGTERM, request_stop);
}

TrainConsole::~TrainConsole() {
  std::signal(SIGINT, old_int_);
  std::signal(SIGTERM, old_term_);
  if (log_) std::fclose(log_);
}

void TrainConsole::say(const std::string& line) {
  if (!quiet_) std::fprintf(stderr, "%s%s\n", tty_ ? "\r\033[K" : "", line.c_str());
  if (log_) {
    std::fprintf(log_, "%s\n", line.c_str());
    std::fflush(log_);
  }
}

void TrainConsole::progress(const std::string& line, int step, int steps) {
  const bool tenth = step % 10 == 0 || step == steps;
  if (!quiet_) {
    if (tty_)
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
    else if (tenth)
      std::fprintf(stderr, "%s\n", line.c_str());
  }
  if (log_ && tenth) {
    std::fprintf(log_, "%s\n", line.c_str());
    std::fflush(log_);
  }
}

void add_train_loop_options(CLI::App& cmd, model::TrainLoopOptions& o,
                            const std::string& batch_help) {
  cmd.add_option("--steps", o.steps, "Optimizer steps in total (a resumed run continues to this)")
      ->capture_default_str();
  cmd.add_option("--batch,-b", o.batch, batch_help)->capture_default_str();
  cmd.add_option("--lr", o.lr, "Peak AdamW learning rate")->capture_default_str();
  cmd.add_option("--warmup", o.warmup, "Linear warm-up steps before the cosine decay")
      ->capture_default_str();
  cmd.add_option("--min-lr-ratio", o.min_lr_ratio, "Cosine decays to lr x this")
      ->capture_default_str();
  cmd.add_option("--weight-decay", o.weight_decay, "AdamW decoupled weight decay")
      ->capture_default_str();
  cmd.add_option("--grad-clip", o.grad_clip, "Max global gradient norm (0 = off)")
      ->capture_default_str();
  cmd.add_option("--seed", o.seed, "Seed of the initialisation, data order and random choices")
      ->capture_default_str();
  cmd.add_flag("--deterministic", o.deterministic, "Use torch's deterministic algorithms only");
  cmd.add_flag("--bf16", o.bf16,
               "bf16 autocast on the CPU (AVX-512 BF16); weights and gradients stay fp32");
  cmd.add_flag(
      "--resume", o.resume,
      "Continue the run in --out from its last checkpoint (same results as uninterrupted)");
  cmd.add_option("--checkpoint-every", o.checkpoint_every, "Steps between checkpoints")
      ->capture_default_str();
  cmd.add_option("--val-every", o.val_every, "Steps between validations (0 = never)")
      ->capture_default_str();
  cmd.add_option("--threads", o.threads, "Intra-op threads (0 = all cores)")->capture_default_str();
}

bool TrainConsole::stop_requested() const {
  return g_stop_requested.load();
}

}  // namespace occ::app
