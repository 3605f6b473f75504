// Training the scene tokenizer (`occ train tokenizer`): AdamW with linear warm-up and cosine decay,
// background data loading, periodic validation (recon mIoU/IoU through analysis/occupancy_metrics),
// checkpoints in safetensors that resume bit-exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "model/tokenizer_config.h"
#include "model/training_options.h"
#include "scenes/grid.h"

namespace occ::model {

// Frames by index; `load` may be called from the loader thread.
struct FrameSource {
  size_t count = 0;
  std::function<OccupancyGrid(size_t)> load;
  std::string name;  // for messages, e.g. "data/gen:train"
};
// All frames of a split of the dataset at `root` (gts/... + occ_infos.json).
FrameSource dataset_frames(const std::filesystem::path& root, const std::string& split);
// Frames held in memory (tests, overfitting).
FrameSource memory_frames(std::vector<OccupancyGrid> grids, std::string name);

// The shared loop options (model/training_options.h) plus the tokenizer's own.
struct TrainTokenizerOptions : TrainLoopOptions {
  // Shipped name or JSON path; empty: "default" for a new run. A resumed run keeps the
  // checkpoint's config; one given with --resume replaces only its loss weights and must describe
  // the same network.
  std::string config;
  // Fine-tuning: a new run (step 0, fresh optimiser) whose weights start from this tokenizer file
  // (fp16 or fp32, e.g. the shipped weights) instead of the seed. Its network is kept; --config may
  // then change only the tunable keys, as with --resume. Not with --resume.
  std::filesystem::path init;
  int val_frames = 24;  // validation frames (evenly spaced over the val split)
};

struct TrainProgress {
  int step = 0, steps = 0;  // steps done, total
  double loss = 0, ce_geo = 0, lovasz_geo = 0, ce_sem = 0, lovasz_sem = 0, embed = 0;
  double lr = 0;
  double perplexity = 0;
  double usage = 0;  // share of codes picked at least once over the last 50 steps
  int revived = 0;   // codes revived so far
  double steps_per_s = 0, eta_s = 0;
};

struct ValidationResult {
  int step = 0;
  double miou = 0, iou = 0;  // in [0, 1], OccWorld convention (all voxels)
  double usage = 0;          // share of codes used over the validation frames
  int frames = 0;
};

struct TrainCallbacks {
  std::function<void(const TrainProgress&)> on_step;  // every step
  std::function<void(const ValidationResult&)> on_validation;
  std::function<void(const std::string&)> on_message;  // checkpoints, resume, revivals
  std::function<bool()> should_stop;                   // checked after each step
};

struct TrainResult {
  int steps_done = 0;
  ValidationResult validation;  // the last one
  double seconds = 0;
  int64_t parameters = 0;
  std::filesystem::path weights;  // out/tokenizer.safetensors (fp16, for inference)
};

// Files in the run folder.
std::filesystem::path checkpoint_path(const std::filesystem::path& out);        // fp32 + metadata
std::filesystem::path optimizer_state_path(const std::filesystem::path& out);   // AdamW moments
std::filesystem::path exported_weights_path(const std::filesystem::path& out);  // fp16

TrainResult train_tokenizer(const TrainTokenizerOptions& options, const FrameSource& train,
                            const FrameSource& val, const TrainCallbacks& callbacks = {});

}  // namespace occ::model
