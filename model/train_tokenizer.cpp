// The tokenizer's training loop. Everything that influences training is a function of (seed,
// step): the data order, the codebook init and revivals. With the weights, the AdamW moments and
// the usage EMA in the checkpoint, a resumed run therefore repeats an uninterrupted one exactly.
#include "model/train_tokenizer.h"

#include <ATen/autocast_mode.h>
#include <torch/optim/adamw.h>
#include <torch/nn/utils/clip_grad.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "analysis/occupancy_metrics.h"
#include "model/internal/tokenizer_net.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::model {
namespace {

constexpr int kUsageWindow = 50;

// bf16 autocast on the CPU for the guard's lifetime (libtorch 1.13 has no C++ RAII guard).
class CpuAutocast {
 public:
  explicit CpuAutocast(bool enable) : enable_(enable) {
    if (!enable_) return;
    previous_ = at::autocast::is_cpu_enabled();
    at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
    at::autocast::set_cpu_enabled(true);
  }
  ~CpuAutocast() {
    if (!enable_) return;
    at::autocast::set_cpu_enabled(previous_);
    at::autocast::clear_cache();
  }
  CpuAutocast(const CpuAutocast&) = delete;
  CpuAutocast& operator=(const CpuAutocast&) = delete;

 private:
  bool enable_, previous_ = false;
};

// Index of the training frame used as sample b of step s: epochs are seeded permutations.
class DataOrder {
 public:
  DataOrder(size_t n, uint64_t seed) : n_(n), seed_(seed) {}
  size_t frame(int64_t step, int batch, int b) {
    const uint64_t k = uint64_t(step) * uint64_t(batch) + uint64_t(b);
    const uint64_t epoch = k / n_;
    if (epoch != epoch_ || perm_.empty()) {
      perm_.resize(n_);
      for (size_t i = 0; i < n_; ++i) perm_[i] = i;
      std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ull + epoch + 1);
      for (size_t i = n_ - 1; i > 0; --i) std::swap(perm_[i], perm_[rng() % (i + 1)]);
      epoch_ = epoch;
    }
    return perm_[k % n_];
  }

 private:
  size_t n_;
  uint64_t seed_;
  uint64_t epoch_ = ~0ull;
  std::vector<size_t> perm_;
};

// Loads and batches the frames of steps [first, last) on a background thread, two batches ahead.
class BatchLoader {
 public:
  BatchLoader(const FrameSource& source, const TokenizerConfig& config, uint64_t seed, int batch, int first, int last)
      : source_(source), config_(config), order_(source.count, seed), batch_(batch), next_(first), last_(last) {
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

  VoxelBatch pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return !queue_.empty() || error_; });
    if (error_) std::rethrow_exception(error_);
    VoxelBatch b = std::move(queue_.front());
    queue_.pop_front();
    cv_.notify_all();
    return b;
  }

 private:
  void run() {
    try {
      for (int step = next_; step < last_; ++step) {
        std::vector<OccupancyGrid> grids;
        for (int b = 0; b < batch_; ++b) grids.push_back(source_.load(order_.frame(step, batch_, b)));
        std::vector<const OccupancyGrid*> ptrs;
        for (const auto& g : grids) ptrs.push_back(&g);
        VoxelBatch vb = make_voxel_batch(ptrs, config_);
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return queue_.size() < 2 || stop_; });
        if (stop_) return;
        queue_.push_back(std::move(vb));
        cv_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      cv_.notify_all();
    }
  }

  const FrameSource& source_;
  TokenizerConfig config_;
  DataOrder order_;
  int batch_, next_, last_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<VoxelBatch> queue_;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

double learning_rate(const TrainTokenizerOptions& o, int step) {
  if (step < o.warmup) return o.lr * double(step + 1) / double(o.warmup);
  const double span = std::max(1, o.steps - o.warmup);
  const double t = std::min(1.0, double(step - o.warmup) / span);
  return o.lr * (o.min_lr_ratio + (1 - o.min_lr_ratio) * 0.5 * (1 + std::cos(M_PI * t)));
}

std::string state_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

SafeTensors optimizer_state(torch::optim::AdamW& opt, TokenizerNet& net) {
  SafeTensors st;
  for (const auto& p : net->named_parameters(true)) {
    auto it = opt.state().find(state_key(p.value()));
    if (it == opt.state().end()) continue;
    auto& s = static_cast<torch::optim::AdamWParamState&>(*it->second);
    st.tensors["exp_avg." + p.key()] = tensor_to_data(s.exp_avg(), DType::F32);
    st.tensors["exp_avg_sq." + p.key()] = tensor_to_data(s.exp_avg_sq(), DType::F32);
    st.tensors["step." + p.key()] = tensor_to_data(torch::tensor({s.step()}, torch::kLong), DType::F32);
  }
  return st;
}

void load_optimizer_state(torch::optim::AdamW& opt, TokenizerNet& net, const SafeTensors& st, const std::string& where) {
  for (const auto& p : net->named_parameters(true)) {
    auto a = st.tensors.find("exp_avg." + p.key()), b = st.tensors.find("exp_avg_sq." + p.key()),
         s = st.tensors.find("step." + p.key());
    if (a == st.tensors.end() || b == st.tensors.end() || s == st.tensors.end())
      throw Error(where, "optimizer state lacks parameter " + p.key());
    auto state = std::make_unique<torch::optim::AdamWParamState>();
    auto exp_avg = data_to_tensor(a->second), exp_avg_sq = data_to_tensor(b->second);
    if (exp_avg.sizes() != p.value().sizes() || exp_avg_sq.sizes() != p.value().sizes())
      throw Error(where, "optimizer state of " + p.key() + " has the wrong shape");
    state->exp_avg(exp_avg);
    state->exp_avg_sq(exp_avg_sq);
    state->step(data_to_tensor(s->second).item<int64_t>());
    opt.state()[state_key(p.value())] = std::move(state);
  }
}

std::mt19937_64 step_rng(uint64_t seed, int step, uint64_t stream) {
  return std::mt19937_64(seed * 0x2545F4914F6CDD1Dull + uint64_t(step) * 0x9E3779B97F4A7C15ull + stream);
}

ValidationResult validate(TokenizerNet& net, const FrameSource& val, int frames, int step, bool bf16) {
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

std::filesystem::path checkpoint_path(const std::filesystem::path& out) { return out / "checkpoint.safetensors"; }
std::filesystem::path optimizer_state_path(const std::filesystem::path& out) {
  return out / "checkpoint.optim.safetensors";
}
std::filesystem::path exported_weights_path(const std::filesystem::path& out) { return out / "tokenizer.safetensors"; }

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

TrainResult train_tokenizer(const TrainTokenizerOptions& o, const FrameSource& train, const FrameSource& val,
                            const TrainCallbacks& cb) {
  const auto t_start = std::chrono::steady_clock::now();
  auto message = [&](const std::string& m) {
    if (cb.on_message) cb.on_message(m);
  };
  if (train.count == 0) throw Error(train.name, "the training split has no frames");
  if (o.steps <= 0 || o.batch <= 0) throw Error("train tokenizer", "steps and batch must be positive");
  if (o.lr <= 0 || o.warmup < 0) throw Error("train tokenizer", "lr must be positive and warmup >= 0");
  if (o.out.empty()) throw Error("train tokenizer", "an output folder is required");
  if (o.threads > 0)
    torch::set_num_threads(o.threads);
  else
    configure_torch_threads();
  at::globalContext().setDeterministicAlgorithms(o.deterministic, /*warn_only=*/false);

  // Model and optimiser: fresh from the seed, or the checkpoint's.
  TokenizerNet net{nullptr};
  int start = 0;
  SafeTensors ckpt;
  if (o.resume) {
    if (!std::filesystem::exists(checkpoint_path(o.out)))
      throw Error(checkpoint_path(o.out).string(), "no checkpoint to resume from");
    ckpt = read_safetensors(checkpoint_path(o.out));
    net = load_tokenizer_weights(ckpt, checkpoint_path(o.out).string());
    start = std::stoi(ckpt.metadata.at("step"));
    if (!o.config.empty()) {
      // A later leg may change what is optimised (loss weights), never the network.
      const TokenizerConfig wanted = load_tokenizer_config(o.config);
      const std::string key = net->config.architecture_difference(wanted);
      if (!key.empty())
        throw Error(o.config, "\"" + key + "\" differs from the checkpoint's config in " + checkpoint_path(o.out).string() +
                                  "; a resumed run can change only the loss weights (w_*, sem_class_weights, "
                                  "geo_class_weights) and the decision rule (occupied_margin, class_prior_correction)");
      net->config.take_tunable_keys(wanted);
      message("loss weights and decision rule from " + o.config);
    }
  } else {
    torch::manual_seed(o.seed);
    net = TokenizerNet(load_tokenizer_config(o.config.empty() ? "default" : o.config));
  }
  const TokenizerConfig& config = net->config;
  net->train();
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  if (o.resume) {
    SafeTensors os = read_safetensors(optimizer_state_path(o.out));
    if (os.metadata["step"] != ckpt.metadata["step"])
      throw Error(optimizer_state_path(o.out).string(),
                  "optimizer state is of step " + os.metadata["step"] + ", the checkpoint of step " + ckpt.metadata["step"]);
    load_optimizer_state(opt, net, os, optimizer_state_path(o.out).string());
    message("resumed from " + checkpoint_path(o.out).string() + " at step " + std::to_string(start));
  }

  TrainResult result;
  result.parameters = net->parameter_count();
  result.weights = exported_weights_path(o.out);
  int revived_total = o.resume ? std::stoi(ckpt.metadata.count("revived") ? ckpt.metadata["revived"] : "0") : 0;

  auto save = [&](int step, const ValidationResult& v) {
    std::map<std::string, std::string> meta = {{"step", std::to_string(step)},
                                               {"seed", std::to_string(o.seed)},
                                               {"steps", std::to_string(o.steps)},
                                               {"batch", std::to_string(o.batch)},
                                               {"lr", std::to_string(o.lr)},
                                               {"revived", std::to_string(revived_total)},
                                               {"train_data", train.name}};
    if (v.frames > 0) {
      meta["val_miou"] = std::to_string(v.miou);
      meta["val_iou"] = std::to_string(v.iou);
      meta["val_step"] = std::to_string(v.step);
    }
    SafeTensors os = optimizer_state(opt, net);
    os.metadata = {{"step", std::to_string(step)}};
    // Moments first: a checkpoint never points at moments older than itself.
    write_safetensors(optimizer_state_path(o.out), os);
    write_safetensors(checkpoint_path(o.out), tokenizer_weights(net, DType::F32, meta));
    write_safetensors(exported_weights_path(o.out), tokenizer_weights(net, DType::F16, meta));
    message("checkpoint at step " + std::to_string(step) + " -> " + checkpoint_path(o.out).string());
  };

  std::filesystem::create_directories(o.out);
  BatchLoader loader(train, config, o.seed, o.batch, start, o.steps);
  std::vector<torch::Tensor> window;  // per-step "code used" masks over the last kUsageWindow steps
  auto t_loop = std::chrono::steady_clock::now();
  int step = start;
  ValidationResult last_val;
  while (step < o.steps) {
    VoxelBatch batch = loader.pop();
    const double lr = learning_rate(o, step);
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);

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
          out.z.detach().permute({0, 2, 3, 1}).reshape({-1, config.latent_channels}), config.revive_threshold, rng);
      revived_total += n;
      if (n > 0) message("revived " + std::to_string(n) + " dead codes at step " + std::to_string(step + 1));
    }
    ++step;

    window.push_back(torch::bincount(out.q.indices.reshape(-1), {}, config.codebook_size) > 0);
    if (int(window.size()) > kUsageWindow) window.erase(window.begin());
    if (cb.on_step) {
      TrainProgress p;
      p.step = step;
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
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
      p.steps_per_s = double(step - start) / std::max(secs, 1e-9);
      p.eta_s = double(o.steps - step) / std::max(p.steps_per_s, 1e-9);
      cb.on_step(p);
    }
    const bool stop = cb.should_stop && cb.should_stop();
    if (o.val_every > 0 && (step % o.val_every == 0 || step == o.steps)) {
      last_val = validate(net, val, o.val_frames, step, o.bf16);
      if (cb.on_validation && last_val.frames > 0) cb.on_validation(last_val);
    }
    if (step % std::max(1, o.checkpoint_every) == 0 || step == o.steps || stop) save(step, last_val);
    if (stop) {
      message("stopped at step " + std::to_string(step) + "; continue with --resume");
      break;
    }
  }
  result.steps_done = step;
  result.validation = last_val;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace occ::model
