// What every `occ train ...` command shows and logs: Ctrl-C / SIGTERM finish the current step and
// checkpoint (the trainer polls stop_requested()), messages go to stderr and RUN/train.log, and
// the progress line is rewritten in place on a terminal, a plain line every 10 steps otherwise.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "model/training_options.h"

namespace occ::app {

// The flags every trainer shares (--steps, --batch, --lr, ..., --resume, --threads); the
// defaults shown are o's. `batch_help` says what one batch item is.
void add_train_loop_options(CLI::App& cmd, model::TrainLoopOptions& o,
                            const std::string& batch_help);

// "1h05m" / "3m07s"; "?" for unknown or absurd values.
std::string format_duration(double seconds);

class TrainConsole {
 public:
  // Opens (appends to) run/train.log and installs the stop handlers until destruction.
  TrainConsole(const std::filesystem::path& run, bool quiet);
  ~TrainConsole();
  TrainConsole(const TrainConsole&) = delete;
  TrainConsole& operator=(const TrainConsole&) = delete;

  void say(const std::string& line);  // stderr (unless quiet) and the log
  // The progress line of step `step` of `steps`.
  void progress(const std::string& line, int step, int steps);
  bool stop_requested() const;

 private:
  bool quiet_, tty_;
  std::FILE* log_ = nullptr;
  void (*old_int_)(int) = nullptr;
  void (*old_term_)(int) = nullptr;
};

}  // namespace occ::app
