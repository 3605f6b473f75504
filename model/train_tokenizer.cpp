// The tokenizer's training loop. Everything that influences training is a function of (seed,
// step): the data order, the codebook init and revivals. With the weights, the AdamW moments and
// the usage EMA in the checkpoint, a resumed run therefore repeats an uninterrupted one exactly.
#include "model/train_tokenizer.h"

#include <torch/torch.h>

#include <chrono>

#include "analysis/occupancy_metrics.h"
#include "model/internal/tokenizer_net.h"
#include "model/internal/training_loop.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::model {
namespace {

constexpr int kUsageWindow = 50;

ValidationResult validate(TokenizerNet& net, const FrameSource& val, int frames, int step,
                          bool bf16) {
  ValidationResult r;
  r.step = step;
  if (val.count == 0 || frames <= 0) return r;
  torch::NoGradGuard no_grad;
  CpuAutocast autocast(bf16);
  net->eval();
  OccupancyMetrics metrics = OccupancyMetrics::reconstruction(MetricConvention::OccWorld);
  const size_t n = std::min(size_t(frames), val.count);
  std::vector<bool> used(size_t(net->config.codebook_size), false);
  for (size_t i = 0; i < n; ++i) {
    const size_t index = i * val.count / n;  // evenly spaced over the split
    OccupancyGrid gt = val.load(index);
    VoxelBatch vb = make_voxel_batch({&gt}, net->config);
    ForwardOut out = forward_net(net, vb);
    auto pred = predict_labels(net, out.voxel_features, out.geo_logits).contiguous();
    metrics.add(0, pred.data_ptr<uint8_t>(), gt.semantics.data(), nullptr, gt.semantics.size(),
                val.name + "[" + std::to_string(index) + "]");
    auto idx = out.q.indices.reshape(-1).contiguous();
    const int64_t* p = idx.data_ptr<int64_t>();
    for (int64_t k = 0; k < idx.numel(); ++k) used[size_t(p[k])] = true;
  }
  net->train();
  const StepScores s = metrics.scores(0);
  r.miou = s.miou;
  r.iou = s.iou;
  r.frames = int(n);
  r.usage = double(std::count(used.begin(), used.end(), true)) / double(used.size());
  return r;
}

}  // namespace

std::filesystem::path checkpoint_path(const std::filesystem::path& out) {
  return out / "checkpoint.safetensors";
}
std::filesystem::path optimizer_state_path(const std::filesystem::path& out) {
  return out / "checkpoint.optim.safetensors";
}
std::filesystem::path exported_weights_path(const std::filesystem::path& out) {
  return out / "tokenizer.safetensors";
}

FrameSource dataset_frames(const std::filesystem::path& root, const std::string& split) {
  Dataset ds = read_dataset(root);
  auto paths = std::make_shared<std::vector<std::filesystem::path>>();
  for (const Scene* scene : ds.split(split))
    for (const Frame& f : scene->frames) paths->push_back(frame_labels_path(root, *scene, f));
  FrameSource src;
  src.count = paths->size();
  src.name = root.string() + ":" + split;
  src.load = [paths](size_t i) { return read_labels_npz(paths->at(i)); };
  return src;
}

FrameSource memory_frames(std::vector<OccupancyGrid> grids, std::string name) {
  auto shared = std::make_shared<std::vector<OccupancyGrid>>(std::move(grids));
  FrameSource src;
  src.count = shared->size();
  src.name = std::move(name);
  src.load = [shared](size_t i) { return shared->at(i); };
  return src;
}

TrainResult train_tokenizer(const TrainTokenizerOptions& o, const FrameSource& train,
                            const FrameSource& val, const TrainCallbacks& cb) {
  const auto t_start = std::chrono::steady_clock::now();
  auto message = [&](const std::string& m) {
    if (cb.on_message) cb.on_message(m);
  };
  if (train.count == 0) throw Error(train.name, "the training split has no frames");
  prepare_training(o, "train tokenizer");

  // Model and optimiser: fresh from the seed, or the checkpoint's.
  TokenizerNet net{nullptr};
  int start = 0;
  SafeTensors ckpt;
  if (o.resume && !o.init.empty())
    throw Error(o.init.string(), "--init starts a new run; it cannot be combined with --resume");
  auto take_tunable_config = [&](const std::string& from) {
    // A later leg may change what is optimised (loss weights), never the network.
    const TokenizerConfig wanted = load_tokenizer_config(o.config);
    const std::string key = net->config.architecture_difference(wanted);
    if (!key.empty())
      throw Error(o.config,
                  "\"" + key + "\" differs from the config in " + from +
                      "; a resumed or fine-tuned run can change only the loss weights (w_*, "
                      "sem_class_weights, geo_class_weights) and the decision rule "
                      "(occupied_margin, class_prior_correction)");
    net->config.take_tunable_keys(wanted);
    message("loss weights and decision rule from " + o.config);
  };
  if (o.resume) {
    if (!std::filesystem::exists(checkpoint_path(o.out)))
      throw Error(checkpoint_path(o.out).string(), "no checkpoint to resume from");
    ckpt = read_safetensors(checkpoint_path(o.out));
    net = load_tokenizer_weights(ckpt, checkpoint_path(o.out).string());
    start = std::stoi(ckpt.metadata.at("step"));
    if (!o.config.empty()) take_tunable_config(checkpoint_path(o.out).string());
  } else if (!o.init.empty()) {
    torch::manual_seed(o.seed);
    if (!std::filesystem::exists(o.init)) throw Error(o.init.string(), "no such tokenizer weights");
    net = load_tokenizer_weights(read_safetensors(o.init), o.init.string());
    if (!o.config.empty()) take_tunable_config(o.init.string());
    message("fine-tuning from " + o.init.string());
  } else {
    torch::manual_seed(o.seed);
    net = TokenizerNet(load_tokenizer_config(o.config.empty() ? "default" : o.config));
  }
  const TokenizerConfig& config = net->config;
  net->train();
  torch::optim::AdamW opt(net->parameters(),
                          torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  if (o.resume) {
    const SafeTensors os = read_optimizer_state(optimizer_state_path(o.out), ckpt.metadata["step"]);
    load_adamw_state(opt, net->named_parameters(true), os, optimizer_state_path(o.out).string());
    message("resumed from " + checkpoint_path(o.out).string() + " at step " +
            std::to_string(start));
  }

  TrainResult result;
  result.parameters = net->parameter_count();
  result.weights = exported_weights_path(o.out);
  int revived_total =
      o.resume ? std::stoi(ckpt.metadata.count("revived") ? ckpt.metadata["revived"] : "0") : 0;

  auto save = [&](int step, const ValidationResult& v) {
    std::map<std::string, std::string> meta = {
        {"step", std::to_string(step)},     {"seed", std::to_string(o.seed)},
        {"steps", std::to_string(o.steps)}, {"batch", std::to_string(o.batch)},
        {"lr", std::to_string(o.lr)},       {"revived", std::to_string(revived_total)},
        {"train_data", train.name}};
    if (v.frames > 0) {
      meta["val_miou"] = std::to_string(v.miou);
      meta["val_iou"] = std::to_string(v.iou);
      meta["val_step"] = std::to_string(v.step);
    }
    const SafeTensors fp32 = tokenizer_weights(net, DType::F32, meta),
                      fp16 = tokenizer_weights(net, DType::F16, meta);
    write_checkpoint(optimizer_state_path(o.out), adamw_state(opt, net->named_parameters(true)),
                     step,
                     {{checkpoint_path(o.out), &fp32}, {exported_weights_path(o.out), &fp16}});
    message("checkpoint at step " + std::to_string(step) + " -> " +
            checkpoint_path(o.out).string());
  };

  std::filesystem::create_directories(o.out);
  DataOrder order(train.count, o.seed);  // used on the loader thread only
  BatchLoader<VoxelBatch> loader(
      [&](int step) {
        std::vector<OccupancyGrid> grids;
        for (int b = 0; b < o.batch; ++b) grids.push_back(train.load(order.item(step, o.batch, b)));
        std::vector<const OccupancyGrid*> ptrs;
        for (const auto& g : grids) ptrs.push_back(&g);
        return make_voxel_batch(ptrs, config);
      },
      start, o.steps);
  std::vector<torch::Tensor> window;  // per-step "code used" masks over the last kUsageWindow steps
  const LoopClock clock(start);
  ValidationResult last_val;
  LoopHooks hooks;
  hooks.train_step = [&](int step) {
    VoxelBatch batch = loader.pop();
    const double lr = learning_rate(o, step);
    set_learning_rate(opt, lr);

    if (net->quantizer->initialised.item<float>() == 0) {
      // Data-dependent codebook init: codes start on encoder outputs, so none starts dead.
      torch::NoGradGuard no_grad;
      auto z = net->encoder(batch);
      auto rng = step_rng(o.seed, step, 1);
      net->quantizer->init_from(z.permute({0, 2, 3, 1}).reshape({-1, config.latent_channels}), rng);
    }
    LossTerms loss;
    ForwardOut out;
    {
      CpuAutocast autocast(o.bf16);
      out = forward_net(net, batch);
      loss = tokenizer_loss(net, batch, out);
    }
    opt.zero_grad();
    loss.total.backward();
    if (o.grad_clip > 0) torch::nn::utils::clip_grad_norm_(net->parameters(), o.grad_clip);
    opt.step();
    net->quantizer->update_usage(out.q.indices);
    if (config.revive_every > 0 && (step + 1) % config.revive_every == 0) {
      auto rng = step_rng(o.seed, step, 2);
      const int n = net->quantizer->revive(
          out.z.detach().permute({0, 2, 3, 1}).reshape({-1, config.latent_channels}),
          config.revive_threshold, rng);
      revived_total += n;
      if (n > 0)
        message("revived " + std::to_string(n) + " dead codes at step " + std::to_string(step + 1));
    }
    const int done = step + 1;

    window.push_back(torch::bincount(out.q.indices.reshape(-1), {}, config.codebook_size) > 0);
    if (int(window.size()) > kUsageWindow) window.erase(window.begin());
    if (cb.on_step) {
      TrainProgress p;
      p.step = done;
      p.steps = o.steps;
      p.loss = loss.total.item<double>();
      p.ce_geo = loss.ce_geo.item<double>();
      p.lovasz_geo = loss.lovasz_geo.item<double>();
      p.ce_sem = loss.ce_sem.item<double>();
      p.lovasz_sem = loss.lovasz_sem.item<double>();
      p.embed = loss.embed.item<double>();
      p.lr = lr;
      p.perplexity = out.q.perplexity.item<double>();
      auto any = window.front().clone();
      for (const auto& w : window) any = any.logical_or(w);
      p.usage = any.to(torch::kFloat).mean().item<double>();
      p.revived = revived_total;
      p.steps_per_s = clock.steps_per_s(done);
      p.eta_s = clock.eta_s(done, o.steps);
      cb.on_step(p);
    }
  };
  hooks.validate = [&](int done) {
    last_val = validate(net, val, o.val_frames, done, o.bf16);
    if (cb.on_validation && last_val.frames > 0) cb.on_validation(last_val);
  };
  hooks.save = [&](int done) { save(done, last_val); };
  hooks.should_stop = cb.should_stop;
  hooks.message = message;
  const int step = run_training_loop(start, o, hooks);
  result.steps_done = step;
  result.validation = last_val;
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace occ::model
