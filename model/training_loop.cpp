// The shared training-loop pieces (model/internal/training_loop.h).
#include "model/internal/training_loop.h"

#include <ATen/autocast_mode.h>

#include <algorithm>
#include <cmath>

#include "model/internal/tokenizer_net.h"
#include "scenes/error.h"

namespace occ::model {

double learning_rate(const TrainLoopOptions& o, int step) {
  if (step < o.warmup) return o.lr * double(step + 1) / double(o.warmup);
  const double span = std::max(1, o.steps - o.warmup);
  const double t = std::min(1.0, double(step - o.warmup) / span);
  return o.lr * (o.min_lr_ratio + (1 - o.min_lr_ratio) * 0.5 * (1 + std::cos(M_PI * t)));
}

CpuAutocast::CpuAutocast(bool enable) : enable_(enable) {
  if (!enable_) return;
  previous_ = at::autocast::is_cpu_enabled();
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::set_cpu_enabled(true);
}

CpuAutocast::~CpuAutocast() {
  if (!enable_) return;
  at::autocast::set_cpu_enabled(previous_);
  at::autocast::clear_cache();
}

size_t DataOrder::item(int64_t step, int batch, int b) {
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

void prepare_training(const TrainLoopOptions& o, const std::string& what) {
  if (o.steps <= 0 || o.batch <= 0) throw Error(what, "steps and batch must be positive");
  if (o.lr <= 0 || o.warmup < 0) throw Error(what, "lr must be positive and warmup >= 0");
  if (o.out.empty()) throw Error(what, "an output folder is required");
  if (o.threads > 0)
    torch::set_num_threads(o.threads);
  else
    configure_torch_threads();
  at::globalContext().setDeterministicAlgorithms(o.deterministic, /*warn_only=*/false);
}

std::mt19937_64 step_rng(uint64_t seed, int step, uint64_t stream) {
  return std::mt19937_64(seed * 0x2545F4914F6CDD1Dull + uint64_t(step) * 0x9E3779B97F4A7C15ull +
                         stream);
}

void set_learning_rate(torch::optim::AdamW& optimizer, double lr) {
  for (auto& g : optimizer.param_groups())
    static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
}

namespace {
// torch::optim keys its per-parameter state by the tensor's impl address.
std::string state_key(const torch::Tensor& p) {
  return c10::guts::to_string(p.unsafeGetTensorImpl());
}
}  // namespace

SafeTensors adamw_state(torch::optim::AdamW& optimizer, const NamedParameters& parameters) {
  SafeTensors st;
  for (const auto& p : parameters) {
    auto it = optimizer.state().find(state_key(p.value()));
    if (it == optimizer.state().end()) continue;
    auto& s = static_cast<torch::optim::AdamWParamState&>(*it->second);
    st.tensors["exp_avg." + p.key()] = tensor_to_data(s.exp_avg(), DType::F32);
    st.tensors["exp_avg_sq." + p.key()] = tensor_to_data(s.exp_avg_sq(), DType::F32);
    st.tensors["step." + p.key()] =
        tensor_to_data(torch::tensor({s.step()}, torch::kLong), DType::F32);
  }
  return st;
}

void load_adamw_state(torch::optim::AdamW& optimizer, const NamedParameters& parameters,
                      const SafeTensors& st, const std::string& where) {
  for (const auto& p : parameters) {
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
    optimizer.state()[state_key(p.value())] = std::move(state);
  }
}

SafeTensors read_optimizer_state(const std::filesystem::path& path,
                                 const std::string& checkpoint_step) {
  if (!std::filesystem::exists(path))
    throw Error(path.string(), "the checkpoint's optimizer state is missing");
  SafeTensors os = read_safetensors(path);
  if (os.metadata["step"] != checkpoint_step)
    throw Error(path.string(), "optimizer state is of step " + os.metadata["step"] +
                                   ", the checkpoint of step " + checkpoint_step);
  return os;
}

void write_checkpoint(
    const std::filesystem::path& optimizer_path, SafeTensors moments, int step,
    const std::vector<std::pair<std::filesystem::path, const SafeTensors*>>& files) {
  moments.metadata = {{"step", std::to_string(step)}};
  write_safetensors(optimizer_path, moments);
  for (const auto& [path, st] : files) write_safetensors(path, *st);
}

LoopClock::LoopClock(int first_step)
    : first_(first_step), start_(std::chrono::steady_clock::now()) {}

double LoopClock::steps_per_s(int step) const {
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return double(step - first_) / std::max(secs, 1e-9);
}

double LoopClock::eta_s(int step, int steps) const {
  return double(steps - step) / std::max(steps_per_s(step), 1e-9);
}

int run_training_loop(int start, const TrainLoopOptions& o, const LoopHooks& hooks) {
  int step = start;
  while (step < o.steps) {
    hooks.train_step(step);
    ++step;
    const bool stop = hooks.should_stop && hooks.should_stop();
    if (o.val_every > 0 && (step % o.val_every == 0 || step == o.steps) && hooks.validate)
      hooks.validate(step);
    if (step % std::max(1, o.checkpoint_every) == 0 || step == o.steps || stop) hooks.save(step);
    if (stop) {
      if (hooks.message)
        hooks.message("stopped at step " + std::to_string(step) + "; continue with --resume");
      break;
    }
  }
  return step;
}

}  // namespace occ::model
