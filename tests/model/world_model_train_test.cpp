// The world model's trainer (model/train_world_model.h) on the tiny world: it learns, a resumed
// run equals an uninterrupted one bit for bit, stage 3's merged weights equal base + adapters,
// and wrong inputs are errors naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "model/train_world_model.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "world_model_data_test.h"

namespace {
namespace fs = std::filesystem;
using namespace occ;
using namespace occ::model;
namespace tw = occ::model::testing;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("occ_wm_train_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

WorldModelSources sources(const tw::TinyWorld& w) {
  WorldModelSources s;
  s.data = w.data.get();
  s.train = w.data->samples("train");
  s.name = "tiny";
  const Scene& scene = w.dataset.scenes[0];
  for (int f = 0; f < 4; ++f) s.captions.push_back({&scene, f, {3 + f, 4, 5}});
  return s;
}

// The tiny decoder with the data's vocabulary layout (a new run requires it).
TrainWorldModelOptions options(const fs::path& dir, const std::string& run,
                               const language::Vocabulary& vocabulary) {
  write_text_atomic(dir / "tiny.json", tw::tiny_world_config(vocabulary).to_json());
  TrainWorldModelOptions o;
  o.config = (dir / "tiny.json").string();
  o.out = dir / run;
  o.steps = 6;
  o.batch = 2;
  o.lr = 5e-3;
  o.warmup = 2;
  o.val_every = 0;
  o.checkpoint_every = 100;
  o.caption_share = 0.5;
  o.seed = 7;
  return o;
}

void expect_same_tensors(const fs::path& a, const fs::path& b) {
  const SafeTensors x = read_safetensors(a), y = read_safetensors(b);
  ASSERT_EQ(x.tensors.size(), y.tensors.size());
  for (const auto& [name, t] : x.tensors) EXPECT_EQ(t.bytes, y.tensors.at(name).bytes) << name;
}

TEST(WorldModelTrain, LearnsAndResumesBitExactly) {
  const fs::path dir = temp_dir("resume");
  const auto w = tw::tiny_world();
  const WorldModelSources src = sources(w);
  TrainWorldModelOptions o = options(dir, "full", w.data->vocabulary());
  double first = 0, last = 0;
  WorldModelCallbacks cb;
  cb.on_step = [&](const WorldModelProgress& p) {
    if (p.step == 1) first = p.loss;
    last = p.loss;
    EXPECT_GT(p.tokens, 0);
  };
  o.steps = 40;
  const WorldModelTrainResult r = train_world_model(o, src, cb);
  EXPECT_EQ(r.steps_done, 40);
  EXPECT_LT(last, 0.5 * first) << "the loss did not fall: " << first << " -> " << last;

  o.steps = 6;
  o.out = dir / "six";
  train_world_model(o, src);
  o.out = dir / "split";
  int calls = 0;
  WorldModelCallbacks stop;
  stop.should_stop = [&] { return ++calls == 3; };
  EXPECT_EQ(train_world_model(o, src, stop).steps_done, 3);
  o.resume = true;
  EXPECT_EQ(train_world_model(o, src).steps_done, 6);
  expect_same_tensors(world_model_checkpoint_path(dir / "six"),
                      world_model_checkpoint_path(dir / "split"));
  expect_same_tensors(world_model_optimizer_path(dir / "six"),
                      world_model_optimizer_path(dir / "split"));
  // Resuming where there is no checkpoint is an error naming the file.
  o.out = dir / "none";
  EXPECT_THROW(train_world_model(o, src), Error);
  fs::remove_all(dir);
}

TEST(WorldModelTrain, InstructionTuningMergedEqualsBasePlusAdapters) {
  const fs::path dir = temp_dir("lora");
  const auto w = tw::tiny_world();
  WorldModelSources src = sources(w);
  TrainWorldModelOptions o = options(dir, "pretrain", w.data->vocabulary());
  train_world_model(o, src);

  for (const SampleRef& s : w.data->samples("train"))
    src.instructions.push_back({w.data->plan_example(s, {6, 7})});
  src.instructions.push_back({w.data->qa_example(w.dataset.scenes[0], 3, {8, 9}, {4, 4})});
  TrainWorldModelOptions i = options(dir, "instruct", w.data->vocabulary());
  i.stage = WorldModelStage::Instruct;
  i.from = dir / "pretrain";
  i.steps = 4;
  i.lr = 2e-2;
  i.lora.rank = 2;
  i.lora.alpha = 4;
  i.lora.targets = {"q_proj", "v_proj", "down_proj"};
  const WorldModelTrainResult r = train_world_model(i, src);
  EXPECT_EQ(r.trainable,
            1 * (2 * (32 + 32) + 2 * (32 + 16) + 2 * (48 + 32)));  // A and B of 3 layers
  ASSERT_TRUE(fs::exists(lora_adapters_path(dir / "instruct")));

  // Base + adapters (unmerged) against the merged export, on one training sequence.
  const SafeTensors base_file = read_safetensors(world_model_checkpoint_path(dir / "pretrain"));
  LlamaNet unmerged = load_world_model_weights(base_file, "base");
  const SafeTensors adapters = read_safetensors(lora_adapters_path(dir / "instruct"));
  for (auto& [name, linear] : unmerged->linears(i.lora.targets)) linear->add_lora(2, 4);
  {
    torch::NoGradGuard no_grad;
    for (const auto& p : unmerged->named_parameters(true))
      if (p.key().find(".lora.") != std::string::npos)
        p.value().copy_(data_to_tensor(adapters.tensors.at(p.key())));
  }
  const SafeTensors merged_file = read_safetensors(world_model_weights_path(dir / "instruct"));
  LlamaNet merged = load_world_model_weights(merged_file, "merged");
  const TrainingExample ex = src.instructions.front().example;
  const std::vector<const TokenSequence*> seqs{&ex.tokens};
  {
    torch::NoGradGuard no_grad;
    const auto a = unmerged->forward(make_ids(seqs, torch::kCPU), make_layout(seqs, torch::kCPU));
    const auto b = merged->forward(make_ids(seqs, torch::kCPU), make_layout(seqs, torch::kCPU));
    EXPECT_LT((a - b).abs().max().item<double>(), 1e-4);
  }
  // The adapters moved (B starts at zero), the base did not: the merged export differs from the
  // base only in the target layers.
  bool moved = false;
  for (const auto& [name, t] : adapters.tensors)
    if (name.size() > 2 && name.substr(name.size() - 2) == ".b")
      moved |= data_to_tensor(t).abs().max().item<double>() > 0;
  EXPECT_TRUE(moved);
  for (const auto& [name, t] : base_file.tensors) {
    const bool target = name.find("q_proj") != std::string::npos ||
                        name.find("v_proj") != std::string::npos ||
                        name.find("down_proj") != std::string::npos;
    if (!target) {
      EXPECT_EQ(t.bytes, merged_file.tensors.at(name).bytes) << name;
    }
  }
  // Stage 3 resumes bit-exactly too.
  i.out = dir / "instruct-split";
  int calls = 0;
  WorldModelCallbacks stop;
  stop.should_stop = [&] { return ++calls == 2; };
  train_world_model(i, src, stop);
  i.resume = true;
  train_world_model(i, src);
  expect_same_tensors(lora_adapters_path(dir / "instruct"),
                      lora_adapters_path(dir / "instruct-split"));
  fs::remove_all(dir);
}

TEST(WorldModelTrain, ANewRunNeedsTheConfigsVocabulary) {
  const fs::path dir = temp_dir("layout");
  const auto w = tw::tiny_world();
  TrainWorldModelOptions o = options(dir, "run", w.data->vocabulary());
  // The placeholder layout of tiny_world_config_json is not the data's.
  write_text_atomic(dir / "placeholder.json", tw::tiny_world_config_json());
  o.config = (dir / "placeholder.json").string();
  try {
    train_world_model(o, sources(w));
    ADD_FAILURE() << "a config of another vocabulary layout was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("placeholder.json"), std::string::npos) << m;
    EXPECT_NE(m.find("does not fit the data's vocabulary: vocab_size is 60 in the config"),
              std::string::npos)
        << m;
  }
  EXPECT_FALSE(fs::exists(world_model_checkpoint_path(dir / "run")));
  fs::remove_all(dir);
}

TEST(WorldModelTrain, RejectsWeightsOfAnotherVocabulary) {
  const fs::path dir = temp_dir("vocab");
  const auto w = tw::tiny_world();
  WorldModelSources src = sources(w);
  train_world_model(options(dir, "pretrain", w.data->vocabulary()), src);
  // The same world with 17 action bins: other action ids, so the weights do not fit.
  auto other = tw::tiny_world();
  std::vector<Eigen::Vector2d> offsets;
  for (int k = 0; k < 64; ++k) offsets.push_back(Eigen::Vector2d(1.5 + 0.02 * k, -0.5 + 0.02 * k));
  const language::ActionBins bins = language::fit_action_bins(offsets, 17, "test");
  language::TextVocabularyInfo text = other.data->vocabulary().text_info();
  const language::Vocabulary v =
      language::Vocabulary::create(text, other.data->vocabulary().scene_info(), bins);
  TokenCache cache;
  cache.height = cache.width = 2;
  cache.codebook_size = 8;
  cache.tokenizer_step = "1";
  const WorldModelData d(other.dataset, cache, "cache", v, bins, {2, 3});
  WorldModelSources s2;
  s2.data = &d;
  s2.name = "tiny";
  s2.instructions.push_back({w.data->plan_example(w.data->samples("train")[0], {6})});
  TrainWorldModelOptions i = options(dir, "instruct", w.data->vocabulary());
  i.stage = WorldModelStage::Instruct;
  i.from = dir / "pretrain";
  try {
    train_world_model(i, s2);
    ADD_FAILURE() << "weights of another vocabulary were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another vocabulary"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checkpoint.safetensors"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
