// What every training loop of the model takes (the tokenizer's `occ train tokenizer`, the world
// model's `occ train world-model`): schedule, optimiser, checkpoints and resume. The trainers'
// own option structs extend it; model/internal/training_loop.h runs it.
#pragma once

#include <cstdint>
#include <filesystem>

namespace occ::model {

struct TrainLoopOptions {
  std::filesystem::path out;  // run folder (checkpoints, exported weights, log)
  int steps = 2000;
  int batch = 2;
  double lr = 1e-4;            // the paper's
  double min_lr_ratio = 0.05;  // cosine decays to lr * this
  int warmup = 100;
  double weight_decay = 0.01;
  double grad_clip = 1.0;  // max global gradient norm (0 = off)
  uint64_t seed = 0;
  bool deterministic = false;  // torch deterministic algorithms
  bool bf16 = false;           // bf16 autocast on CPU (AVX-512 BF16)
  bool resume = false;         // continue from the run folder's checkpoint
  int checkpoint_every = 100;
  int val_every = 200;
  int threads = 0;  // intra-op threads; 0 = all cores
};

// Linear warm-up over `warmup` steps to lr, then cosine decay to lr * min_lr_ratio at `steps`.
double learning_rate(const TrainLoopOptions& options, int step);

}  // namespace occ::model
