// The pieces every trainer of the model shares (torch types, private to model/): bf16 autocast,
// a seeded data order, a background batch loader, AdamW moments <-> safetensors, checkpoints that
// never point at older moments, and the step loop with its validation / checkpoint / stop rules.
// Everything that influences training is a function of (seed, step), so a run resumed from its
// checkpoint (weights + moments + step) repeats an uninterrupted one bit for bit.
#pragma once

#include <torch/optim/adamw.h>
#include <torch/torch.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "model/safetensors.h"
#include "model/training_options.h"

namespace occ::model {

// bf16 autocast on the CPU for the guard's lifetime (libtorch 1.13 has no C++ RAII guard).
class CpuAutocast {
 public:
  explicit CpuAutocast(bool enable);
  ~CpuAutocast();
  CpuAutocast(const CpuAutocast&) = delete;
  CpuAutocast& operator=(const CpuAutocast&) = delete;

 private:
  bool enable_, previous_ = false;
};

// Index of the training item used as sample b of step s: epochs are seeded permutations of n.
class DataOrder {
 public:
  DataOrder(size_t n, uint64_t seed) : n_(n), seed_(seed) {}
  size_t item(int64_t step, int batch, int b);

 private:
  size_t n_;
  uint64_t seed_;
  uint64_t epoch_ = ~0ull;
  std::vector<size_t> perm_;
};

// Makes the batches of steps [first, last) on a background thread, `ahead` batches in advance.
// `make` runs on that thread only; its exceptions come out of pop().
template <class Batch>
class BatchLoader {
 public:
  BatchLoader(std::function<Batch(int step)> make, int first, int last, size_t ahead = 2)
      : make_(std::move(make)), next_(first), last_(last), ahead_(ahead) {
    thread_ = std::thread([this] { run(); });
  }
  ~BatchLoader() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  Batch pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return !queue_.empty() || error_; });
    if (queue_.empty()) std::rethrow_exception(error_);
    Batch b = std::move(queue_.front());
    queue_.pop_front();
    cv_.notify_all();
    return b;
  }

 private:
  void run() {
    try {
      for (int step = next_; step < last_; ++step) {
        Batch b = make_(step);
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return queue_.size() < ahead_ || stop_; });
        if (stop_) return;
        queue_.push_back(std::move(b));
        cv_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      cv_.notify_all();
    }
  }

  std::function<Batch(int)> make_;
  int next_, last_;
  size_t ahead_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Batch> queue_;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

// Checks the options' ranges (errors name `what`, e.g. "train tokenizer"), then sets the intra-op
// threads and torch's deterministic mode.
void prepare_training(const TrainLoopOptions& options, const std::string& what);

// A generator for random decisions of step `step` (stream tells apart several per step).
std::mt19937_64 step_rng(uint64_t seed, int step, uint64_t stream);

using NamedParameters = torch::OrderedDict<std::string, torch::Tensor>;
void set_learning_rate(torch::optim::AdamW& optimizer, double lr);
// AdamW moments and step counts by parameter name (exp_avg.<name>, exp_avg_sq.<name>, step.<name>).
SafeTensors adamw_state(torch::optim::AdamW& optimizer, const NamedParameters& parameters);
// Strict: every parameter needs its three entries of the right shape; errors name `where`.
void load_adamw_state(torch::optim::AdamW& optimizer, const NamedParameters& parameters,
                      const SafeTensors& state, const std::string& where);

// The optimiser-state file of a checkpoint, checked to be of the checkpoint's step.
SafeTensors read_optimizer_state(const std::filesystem::path& path,
                                 const std::string& checkpoint_step);
// Writes the moments (metadata step) first, then each weights file, each atomically: a
// checkpoint on disk never points at moments older than itself.
void write_checkpoint(
    const std::filesystem::path& optimizer_path, SafeTensors moments, int step,
    const std::vector<std::pair<std::filesystem::path, const SafeTensors*>>& files);

// Steps per second since the loop began, and the time left.
class LoopClock {
 public:
  explicit LoopClock(int first_step);
  double steps_per_s(int step) const;
  double eta_s(int step, int steps) const;

 private:
  int first_;
  std::chrono::steady_clock::time_point start_;
};

struct LoopHooks {
  std::function<void(int step)> train_step;  // runs optimiser step `step` (0-based)
  std::function<void(int done)> validate;    // after `done` steps, when due
  std::function<void(int done)> save;        // after `done` steps, when due or stopping
  std::function<bool()> should_stop;         // checked after each step
  std::function<void(const std::string&)> message;
};
// Runs steps [start, options.steps): validation every val_every steps and at the end, a
// checkpoint every checkpoint_every steps, at the end, and when should_stop says so after a step
// (which then ends the loop). Returns the steps done.
int run_training_loop(int start, const TrainLoopOptions& options, const LoopHooks& hooks);

}  // namespace occ::model
