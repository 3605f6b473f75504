// The world model's training loop on the shared pieces (model/internal/training_loop.h). The
// batch items of step s are functions of (seed, s) (which objective, which sample), so with the
// weights, the AdamW moments and the step in the checkpoint a resumed run repeats an
// uninterrupted one exactly.
#include "model/train_world_model.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "model/internal/training_loop.h"
#include "model/world_model_forecast.h"
#include "scenes/error.h"

namespace occ::model {
namespace {

constexpr const char* kStageKey = "stage";

std::string stage_name(WorldModelStage s) {
  return s == WorldModelStage::Pretrain ? "pretrain" : "instruct";
}

// Cross-entropy terms of one example.
struct ExampleLoss {
  torch::Tensor total;
  double scene_ce = 0, causal_ce = 0;
  int64_t scene_rows = 0, scene_correct = 0;
};

ExampleLoss example_loss(LlamaNet& net, const TrainingExample& ex, double scene_weight) {
  const torch::Device device = net->inv_freq.device();
  const std::vector<const TokenSequence*> seqs{&ex.tokens};
  const torch::Tensor hidden =
      net->forward_hidden(make_ids(seqs, device), make_layout(seqs, device))[0];  // (T, d)
  std::vector<int64_t> scene_rows, scene_targets, causal_rows, causal_targets;
  for (size_t i = 0; i < ex.target.size(); ++i) {
    if (ex.target[i] < 0) continue;
    if (ex.scene_target[i]) {
      scene_rows.push_back(int64_t(i));
      scene_targets.push_back(ex.target[i] - net->config.vocab.scene_begin);
    } else {
      causal_rows.push_back(int64_t(i));
      causal_targets.push_back(ex.target[i]);
    }
  }
  auto as_tensor = [&](const std::vector<int64_t>& v) {
    return torch::tensor(v, torch::kLong).to(device);
  };
  ExampleLoss out;
  out.total = torch::zeros({}, hidden.options().dtype(torch::kFloat));
  if (!scene_rows.empty()) {
    // Queries pick from the scene codes at inference, so their CE runs over those logits only.
    const int64_t b = net->config.vocab.scene_begin, k = net->config.vocab.scene_codes;
    const torch::Tensor logits =
        net->logits(hidden.index_select(0, as_tensor(scene_rows))).narrow(1, b, k);  // (n, K)
    const torch::Tensor target = as_tensor(scene_targets);
    const torch::Tensor ce = torch::nn::functional::cross_entropy(logits, target);
    out.total = out.total + scene_weight * ce;
    out.scene_ce = ce.item<double>();
    out.scene_rows = int64_t(scene_rows.size());
    out.scene_correct = logits.argmax(1).eq(target).sum().item<int64_t>();
  }
  if (!causal_rows.empty()) {
    const torch::Tensor logits =
        net->logits(hidden.index_select(0, as_tensor(causal_rows)));  // (n, V)
    const torch::Tensor ce =
        torch::nn::functional::cross_entropy(logits, as_tensor(causal_targets));
    out.total = out.total + ce;
    out.causal_ce = ce.item<double>();
  }
  return out;
}

// The adapters' parameters by name ("model.layers.0.self_attn.q_proj.lora.a", ...).
NamedParameters lora_parameters(LlamaNet& net) {
  NamedParameters out;
  for (const auto& p : net->named_parameters(true))
    if (p.key().find(".lora.") != std::string::npos) out.insert(p.key(), p.value());
  return out;
}

SafeTensors adapters_file(LlamaNet& net, const LoraOptions& lora,
                          const std::map<std::string, std::string>& meta) {
  SafeTensors st;
  for (const auto& p : lora_parameters(net))
    st.tensors[p.key()] = tensor_to_data(p.value(), DType::F32);
  st.metadata = meta;
  st.metadata["format"] = "occllama-lora-adapters";
  st.metadata["lora_rank"] = std::to_string(lora.rank);
  st.metadata["lora_alpha"] = std::to_string(lora.alpha);
  std::string targets;
  for (const std::string& t : lora.targets) targets += (targets.empty() ? "" : ",") + t;
  st.metadata["lora_targets"] = targets;
  return st;
}

// The base weights with every adapter merged in (W + scale B A), leaving the network as it is.
SafeTensors merged_weights(LlamaNet& net, const LoraOptions& lora,
                           const std::map<std::string, std::string>& meta) {
  torch::NoGradGuard no_grad;
  SafeTensors st = world_model_weights(net, DType::F32, meta);
  for (auto& [name, linear] : net->linears(lora.targets)) {
    if (!linear->lora) continue;
    const torch::Tensor w = linear->weight.to(torch::kFloat) +
                            torch::matmul(linear->lora->b, linear->lora->a) * linear->lora->scale;
    st.tensors[name + ".weight"] = tensor_to_data(w, DType::F32);
  }
  return st;
}

// The vocabulary a weight file was trained with must be the data's: ids would mean other tokens.
void check_vocabulary(const SafeTensors& st, const language::Vocabulary& data_vocab,
                      const std::string& where) {
  const language::Vocabulary v = language::Vocabulary::from_metadata(st.metadata, where);
  if (v != data_vocab)
    throw Error(
        where,
        "was trained with another vocabulary than this data's (text tokenizer, token cache or "
        "action bins differ)");
}

std::filesystem::path resolve_from(const std::filesystem::path& from) {
  if (std::filesystem::is_directory(from)) return world_model_checkpoint_path(from);
  return from;
}

}  // namespace

std::filesystem::path world_model_checkpoint_path(const std::filesystem::path& out) {
  return out / "checkpoint.safetensors";
}
std::filesystem::path world_model_optimizer_path(const std::filesystem::path& out) {
  return out / "checkpoint.optim.safetensors";
}
std::filesystem::path world_model_weights_path(const std::filesystem::path& out) {
  return out / "world_model.safetensors";
}
std::filesystem::path lora_adapters_path(const std::filesystem::path& out) {
  return out / "lora.safetensors";
}

WorldModelTrainResult train_world_model(const TrainWorldModelOptions& o,
                                        const WorldModelSources& src,
                                        const WorldModelCallbacks& cb) {
  const auto t_start = std::chrono::steady_clock::now();
  auto message = [&](const std::string& m) {
    if (cb.on_message) cb.on_message(m);
  };
  if (!src.data) throw Error("train world-model", "no data");
  const WorldModelData& data = *src.data;
  const bool instruct = o.stage == WorldModelStage::Instruct;
  if (!instruct && src.train.empty()) throw Error(src.name, "has no world-model training sample");
  if (instruct && src.instructions.empty()) throw Error(src.name, "has no instruction example");
  if (o.caption_share < 0 || o.caption_share > 1)
    throw Error("--caption-share", "must be in [0, 1]");
  prepare_training(o, "train world-model");

  // The network: a checkpoint of this run, the stage-2 weights (stage 3), or fresh.
  const std::filesystem::path ckpt_path = world_model_checkpoint_path(o.out);
  LlamaNet net{nullptr};
  int start = 0;
  SafeTensors ckpt;
  if (instruct) {
    if (o.from.empty())
      throw Error("train world-model", "--stage instruct needs --from (a stage-2 run or weights)");
    const std::filesystem::path base = resolve_from(o.from);
    const SafeTensors st = read_safetensors(base);
    check_vocabulary(st, data.vocabulary(), base.string());
    net = load_world_model_weights(st, base.string());
    for (auto& p : net->parameters()) p.set_requires_grad(false);
    torch::manual_seed(o.seed);
    for (auto& [name, linear] : net->linears(o.lora.targets))
      linear->add_lora(o.lora.rank, o.lora.alpha);
    if (o.resume) {
      if (!std::filesystem::exists(lora_adapters_path(o.out)))
        throw Error(lora_adapters_path(o.out).string(), "no adapters to resume from");
      ckpt = read_safetensors(lora_adapters_path(o.out));
      NamedParameters adapters = lora_parameters(net);
      torch::NoGradGuard no_grad;
      for (const auto& p : adapters) {
        auto it = ckpt.tensors.find(p.key());
        if (it == ckpt.tensors.end())
          throw Error(lora_adapters_path(o.out).string(),
                      "lacks adapter " + p.key() + " (other rank or targets?)");
        const torch::Tensor t = data_to_tensor(it->second);
        if (t.sizes() != p.value().sizes())
          throw Error(lora_adapters_path(o.out).string(),
                      "adapter " + p.key() + " has the wrong shape");
        p.value().copy_(t);
      }
      start = std::stoi(ckpt.metadata.at("step"));
    }
  } else if (o.resume) {
    if (!std::filesystem::exists(ckpt_path))
      throw Error(ckpt_path.string(), "no checkpoint to resume from");
    ckpt = read_safetensors(ckpt_path);
    check_vocabulary(ckpt, data.vocabulary(), ckpt_path.string());
    net = load_world_model_weights(ckpt, ckpt_path.string());
    start = std::stoi(ckpt.metadata.at("step"));
    if (!o.config.empty()) {
      const WorldModelConfig wanted =
          with_vocabulary(load_world_model_config(o.config), data.vocabulary(), o.config);
      const std::string key = net->config.decoder_difference(wanted);
      if (!key.empty())
        throw Error(o.config, "\"" + key + "\" differs from the checkpoint's config in " +
                                  ckpt_path.string() + "; a resumed run keeps its network");
    }
  } else {
    // The config states the vocabulary it was built for; the data's (text tokenizer, codebook,
    // action bins) must be exactly that, else the error names the config file and what it needs.
    const std::string name = o.config.empty() ? "wm-default" : o.config;
    const std::string file = world_model_config_file(name).string();
    const WorldModelConfig config = load_world_model_config(name);
    require_vocabulary(config, data.vocabulary(), file);
    net = LlamaNet(config, torch::TensorOptions(), true, o.seed);
  }
  net->train();
  const NamedParameters trainable = instruct ? lora_parameters(net) : net->named_parameters(true);
  std::vector<torch::Tensor> params;
  for (const auto& p : trainable) params.push_back(p.value());
  torch::optim::AdamW opt(params, torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  if (o.resume) {
    const SafeTensors os =
        read_optimizer_state(world_model_optimizer_path(o.out), ckpt.metadata["step"]);
    load_adamw_state(opt, trainable, os, world_model_optimizer_path(o.out).string());
    message("resumed from " + (instruct ? lora_adapters_path(o.out) : ckpt_path).string() +
            " at step " + std::to_string(start));
  }

  WorldModelTrainResult result;
  result.parameters = net->parameter_count();
  for (const auto& p : trainable) result.trainable += p.value().numel();
  result.weights = world_model_weights_path(o.out);

  // Validation samples: evenly spaced over the held-out split.
  std::vector<SampleRef> val;
  if (src.tokenizer && o.val_samples > 0 && !src.val.empty()) {
    const size_t n = std::min(size_t(o.val_samples), src.val.size());
    for (size_t i = 0; i < n; ++i) val.push_back(src.val[i * src.val.size() / n]);
  }
  WorldModelValidation last_val;
  auto validate = [&](int step) {
    if (val.empty()) return;
    torch::NoGradGuard no_grad;
    CpuAutocast autocast(o.bf16);
    net->eval();
    const WorldModel model = WorldModelAccess::wrap(net, ModelOptions{});
    const OccupancyMetrics m = score_forecasts(model, *src.tokenizer, data, val, {});
    net->train();
    last_val = {};
    last_val.step = step;
    last_val.samples = int(val.size());
    for (int t = 0; t < m.steps(); ++t) {
      last_val.miou.push_back(m.scores(t).miou);
      last_val.iou.push_back(m.scores(t).iou);
    }
    if (cb.on_validation) cb.on_validation(last_val);
  };

  auto metadata = [&](int step) {
    std::map<std::string, std::string> meta = {
        {"step", std::to_string(step)},
        {"seed", std::to_string(o.seed)},
        {"steps", std::to_string(o.steps)},
        {"batch", std::to_string(o.batch)},
        {"lr", std::to_string(o.lr)},
        {kStageKey, stage_name(o.stage)},
        {"history_frames", std::to_string(data.options().history_frames)},
        {"future_frames", std::to_string(data.options().future_frames)},
        {"train_data", src.name}};
    data.vocabulary().store_in(meta);
    if (instruct) meta["from"] = o.from.string();
    if (last_val.samples > 0) {
      const size_t n = last_val.miou.size();
      meta["val_step"] = std::to_string(last_val.step);
      meta["val_miou_last"] = std::to_string(last_val.miou[n - 1]);
      meta["val_iou_last"] = std::to_string(last_val.iou[n - 1]);
    }
    return meta;
  };
  auto save = [&](int step) {
    const auto meta = metadata(step);
    const SafeTensors moments = adamw_state(opt, trainable);
    if (instruct) {
      const SafeTensors adapters = adapters_file(net, o.lora, meta);
      const SafeTensors merged = merged_weights(net, o.lora, meta);
      write_checkpoint(
          world_model_optimizer_path(o.out), moments, step,
          {{lora_adapters_path(o.out), &adapters}, {world_model_weights_path(o.out), &merged}});
      message("adapters at step " + std::to_string(step) + " -> " +
              lora_adapters_path(o.out).string());
    } else {
      const SafeTensors weights = world_model_weights(net, DType::F32, meta);
      write_checkpoint(world_model_optimizer_path(o.out), moments, step,
                       {{ckpt_path, &weights}, {world_model_weights_path(o.out), &weights}});
      message("checkpoint at step " + std::to_string(step) + " -> " + ckpt_path.string());
    }
  };

  // Batch items of step s: which objective and which item are functions of (seed, s, b).
  std::filesystem::create_directories(o.out);
  const size_t n_main = instruct ? src.instructions.size() : src.train.size();
  DataOrder main_order(n_main, o.seed),
      caption_order(std::max<size_t>(1, src.captions.size()), o.seed + 1);
  const bool captions = !instruct && !src.captions.empty() && o.caption_share > 0;
  BatchLoader<std::vector<TrainingExample>> loader(
      [&](int step) {
        std::vector<TrainingExample> batch;
        for (int b = 0; b < o.batch; ++b) {
          auto rng = step_rng(o.seed, step, 100 + uint64_t(b));
          const bool caption =
              captions && std::uniform_real_distribution<double>(0, 1)(rng) < o.caption_share;
          if (caption) {
            const CaptionItem& c = src.captions[caption_order.item(step, o.batch, b)];
            batch.push_back(data.caption_example(*c.scene, c.frame, c.text));
          } else if (instruct) {
            batch.push_back(src.instructions[main_order.item(step, o.batch, b)].example);
          } else {
            batch.push_back(data.world_model_example(src.train[main_order.item(step, o.batch, b)]));
          }
        }
        return batch;
      },
      start, o.steps);

  const LoopClock clock(start);
  int64_t tokens_seen = 0;
  LoopHooks hooks;
  hooks.train_step = [&](int step) {
    // Gradients on even when the caller holds a NoGradGuard.
    torch::AutoGradMode grad_mode(true);
    const std::vector<TrainingExample> batch = loader.pop();
    const double lr = learning_rate(o, step);
    set_learning_rate(opt, lr);
    opt.zero_grad();
    WorldModelProgress p;
    int64_t scene_rows = 0, scene_correct = 0;
    for (const TrainingExample& ex : batch) {
      ExampleLoss l;
      {
        CpuAutocast autocast(o.bf16);
        l = example_loss(net, ex, o.scene_weight);
      }
      // Gradient accumulation: one example's activations at a time.
      (l.total / double(batch.size())).backward();
      p.loss += l.total.item<double>() / double(batch.size());
      p.scene_ce += l.scene_ce / double(batch.size());
      p.causal_ce += l.causal_ce / double(batch.size());
      scene_rows += l.scene_rows;
      scene_correct += l.scene_correct;
      p.tokens += int64_t(ex.tokens.size());
    }
    if (o.grad_clip > 0) torch::nn::utils::clip_grad_norm_(params, o.grad_clip);
    opt.step();
    tokens_seen += p.tokens;
    if (cb.on_step) {
      const int done = step + 1;
      p.step = done;
      p.steps = o.steps;
      p.lr = lr;
      p.scene_accuracy = scene_rows > 0 ? double(scene_correct) / double(scene_rows) : 0;
      p.steps_per_s = clock.steps_per_s(done);
      p.tokens_per_s = p.steps_per_s * double(tokens_seen) / std::max(1, done - start);
      p.eta_s = clock.eta_s(done, o.steps);
      cb.on_step(p);
    }
  };
  hooks.validate = validate;
  hooks.save = save;
  hooks.should_stop = cb.should_stop;
  hooks.message = message;
  result.steps_done = run_training_loop(start, o, hooks);
  result.validation = last_val;
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace occ::model
