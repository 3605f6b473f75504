// Training the world model (`occ train world-model`): stage 2 (pre-training, all parameters, the
// world-model and scene-caption objectives) and stage 3 (instruction tuning with LoRA adapters).
// The loop, schedule, checkpoints and bit-exact resume are the shared ones
// (model/training_options.h); the sequences come from model/world_model_data.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "model/tokenizer.h"
#include "model/training_options.h"
#include "model/world_model_data.h"

namespace occ::model {

enum class WorldModelStage { Pretrain, Instruct };

struct LoraOptions {
  int rank = 8;
  float alpha = 16;
  std::vector<std::string> targets{"q_proj", "v_proj"};  // Hugging Face short names
};

struct TrainWorldModelOptions : TrainLoopOptions {
  TrainWorldModelOptions() {
    steps = 2000;
    batch = 1;  // the paper's (pre-training)
    lr = 1e-4;  // the paper's
    warmup = 50;
    checkpoint_every = 25;
    val_every = 100;
  }
  WorldModelStage stage = WorldModelStage::Pretrain;
  // A new run: a shipped world-model config name or JSON path ("wm-default"); its vocabulary
  // layout is replaced by the data's. A resumed run keeps the checkpoint's.
  std::string config;
  double caption_share = 0.2;  // share of batch items drawn from the caption objective
  double scene_weight = 1.0;   // loss = scene_weight * CE(queries) + CE(causal next tokens)
  int val_samples = 2;         // held-out samples forecast at each validation
  // Stage 3: the stage-2 weights to start from and the adapters.
  std::filesystem::path from;
  LoraOptions lora;
};

// What one run trains on. Captions and instructions are token ids already.
struct CaptionItem {
  const Scene* scene = nullptr;
  int frame = 0;
  std::vector<int> text;  // caption text ids
};
struct InstructionItem {
  TrainingExample example;  // prompt + answer, the loss on the answer only
};
struct WorldModelSources {
  const WorldModelData* data = nullptr;
  std::vector<SampleRef> train, val;          // world-model samples
  std::vector<CaptionItem> captions;          // scene-caption pairs (stage 2)
  std::vector<InstructionItem> instructions;  // QA and planning prompts (stage 3)
  const SceneTokenizer* tokenizer = nullptr;  // decodes validation forecasts (null: no validation)
  std::string name;                           // for messages, e.g. "runs/gen:train"
};

struct WorldModelProgress {
  int step = 0, steps = 0;
  double loss = 0, scene_ce = 0, causal_ce = 0;  // of the step's batch
  double scene_accuracy = 0;                     // share of query rows whose argmax is right
  double lr = 0;
  int64_t tokens = 0;  // tokens in the step's batch
  double steps_per_s = 0, tokens_per_s = 0, eta_s = 0;
};

struct WorldModelValidation {
  int step = 0, samples = 0;
  std::vector<double> miou, iou;  // per future frame, in [0, 1], OccWorld convention
};

struct WorldModelCallbacks {
  std::function<void(const WorldModelProgress&)> on_step;
  std::function<void(const WorldModelValidation&)> on_validation;
  std::function<void(const std::string&)> on_message;
  std::function<bool()> should_stop;
};

struct WorldModelTrainResult {
  int steps_done = 0;
  int64_t parameters = 0, trainable = 0;
  double seconds = 0;
  WorldModelValidation validation;  // the last one
  std::filesystem::path weights;    // the exported weights (merged adapters in stage 3)
};

// Files in the run folder.
std::filesystem::path world_model_checkpoint_path(const std::filesystem::path& out);  // fp32
std::filesystem::path world_model_optimizer_path(const std::filesystem::path& out);   // AdamW
std::filesystem::path world_model_weights_path(const std::filesystem::path& out);  // for inference
std::filesystem::path lora_adapters_path(const std::filesystem::path& out);        // stage 3

WorldModelTrainResult train_world_model(const TrainWorldModelOptions& options,
                                        const WorldModelSources& sources,
                                        const WorldModelCallbacks& callbacks = {});

}  // namespace occ::model
