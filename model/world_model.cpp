// WorldModel and Generation (model/world_model.h) over LlamaNet: one-shot forward passes, scene
// queries (Algorithm 1), KV-cached generation, and loading weight files and Hugging Face
// checkpoints tensor by tensor from memory maps.
#include <torch/torch.h>

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "model/world_model.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::model {

struct WorldModel::Impl {
  LlamaNet net{nullptr};
  ModelOptions options;
  torch::Device device{torch::kCPU};
  std::map<std::string, std::string> metadata;
};

struct Generation::Impl {
  std::shared_ptr<WorldModel::Impl> model;
  KVCache cache;
  TokenSequence sequence;
  std::vector<float> last_logits;
};

namespace {

namespace fs = std::filesystem;

std::shared_ptr<WorldModel::Impl> make_impl(LlamaNet net, const ModelOptions& options) {
  auto impl = std::make_shared<WorldModel::Impl>();
  impl->device = parse_device(options.device);
  const auto dtype = parse_dtype_option(options.dtype);
  if (dtype == torch::kHalf && impl->device.is_cpu())
    throw Error("--dtype " + options.dtype, "float16 runs on CUDA only (use bfloat16 on the CPU)");
  configure_torch_threads();
  net->to(impl->device, dtype);
  net->eval();
  impl->net = net;
  impl->options = options;
  return impl;
}

// The tokens [from, end) of `s` as a sequence of their own (same positions and blocks).
TokenSequence slice(const TokenSequence& s, size_t from) {
  TokenSequence out;
  out.ids.assign(s.ids.begin() + std::ptrdiff_t(from), s.ids.end());
  out.positions.assign(s.positions.begin() + std::ptrdiff_t(from), s.positions.end());
  out.block.assign(s.block.begin() + std::ptrdiff_t(from), s.block.end());
  out.query.assign(s.query.begin() + std::ptrdiff_t(from), s.query.end());
  return out;
}

// Hidden states (T, d) of a one-shot pass over `s` (no cache), or of its tokens from `from`
// with `cache` holding those before.
torch::Tensor run(WorldModel::Impl& m, const TokenSequence& s, size_t from, KVCache* cache) {
  const TokenSequence part = slice(s, from);
  const auto ids = make_ids({&part}, m.device);
  const auto layout = make_layout({&part}, m.device);
  return m.net->forward_hidden(ids, layout, cache)[0];
}

// Logits (rows, end - begin) over the ids [begin, end) only: the scene codes of S queries need
// S x K, not S x V (for wm-paper, K = 2048 of V = 133064).
torch::Tensor range_logits(WorldModel::Impl& m, const torch::Tensor& hidden, int64_t begin,
                           int64_t end) {
  const torch::Tensor& w =
      m.net->lm_head ? m.net->lm_head->weight : m.net->model->embed_tokens->weight;
  return torch::nn::functional::linear(hidden, w.narrow(0, begin, end - begin)).to(torch::kFloat);
}

Matrix to_matrix(const torch::Tensor& t2d) {
  const auto c = t2d.to(torch::kCPU, torch::kFloat).contiguous();
  Matrix m;
  m.rows = c.size(0);
  m.cols = c.size(1);
  m.values.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return m;
}

std::vector<float> to_vector(const torch::Tensor& t1d) {
  const auto c = t1d.to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

void require_scene_layout(const WorldModelConfig& c, bool queries) {
  if (c.vocab.scene_begin < 0 || c.vocab.scene_codes <= 0)
    throw Error("world model " + c.name,
                "the config has no scene codes in its vocabulary (vocab.scene_begin)");
  if (queries && c.vocab.query_begin < 0)
    throw Error("world model " + c.name,
                "the config has no scene queries in its vocabulary (vocab.query_begin)");
}

// ---------------------------------------------------------------------------------------------
// Checkpoint loading.

// Copies a checkpoint tensor into a parameter (dtype converted), or into its first rows.
void copy_into(torch::Tensor& dst, const TensorView& src, const std::string& where,
               const std::string& name, bool allow_fewer_rows) {
  c10::ScalarType st;
  switch (src.dtype) {
    case DType::F32:
      st = torch::kFloat;
      break;
    case DType::F16:
      st = torch::kHalf;
      break;
    case DType::BF16:
      st = torch::kBFloat16;
      break;
    default:
      throw Error(where, "tensor " + name + " has dtype " + dtype_name(src.dtype) +
                             ", expected F32, F16 or BF16");
  }
  const std::vector<int64_t> want = dst.sizes().vec();
  bool ok = src.shape.size() == want.size();
  for (size_t i = 0; ok && i < want.size(); ++i)
    ok = (i == 0 && allow_fewer_rows) ? (src.shape[0] <= want[0] && src.shape[0] > 0)
                                      : src.shape[i] == want[i];
  if (!ok) {
    std::string have;
    for (int64_t s : src.shape) have += (have.empty() ? "" : ", ") + std::to_string(s);
    throw Error(where, "tensor " + name + " has shape [" + have + "], the model needs " +
                           c10::str(dst.sizes()));
  }
  // A view of the mapped bytes (read only: copy_ never writes its source).
  const auto view =
      torch::from_blob(const_cast<uint8_t*>(src.data), src.shape, torch::TensorOptions(st));
  dst.narrow(0, 0, src.shape[0]).copy_(view);
}

// Rows [from, V) of an embedding-like matrix (V, d): the mean of the rows before plus Gaussian
// noise of 0.1x their per-dimension standard deviation. New tokens start as "an average token"
// (so their logits start near the average and do not dominate a softmax), and the noise breaks
// the symmetry between them.
void initialise_extra_rows(torch::Tensor& w, int64_t from, uint64_t seed) {
  const int64_t V = w.size(0);
  if (from >= V) return;
  const auto old = w.narrow(0, 0, from).to(torch::kFloat);
  const auto mean = old.mean(0), std = old.std(0);  // (d)
  auto gen = at::detail::createCPUGenerator(seed);
  auto noise = torch::empty({V - from, w.size(1)}, torch::kFloat);
  noise.normal_(0.0, 1.0, gen);
  w.narrow(0, from, V - from).copy_(mean.cpu().unsqueeze(0) + 0.1 * std.cpu().unsqueeze(0) * noise);
}

// name -> file of a Hugging Face checkpoint directory.
std::map<std::string, fs::path> hf_weight_files(const fs::path& dir) {
  std::map<std::string, fs::path> out;
  const fs::path single = dir / "model.safetensors", index = dir / "model.safetensors.index.json";
  if (fs::exists(index)) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_file(index));
    } catch (const nlohmann::json::exception& e) {
      throw Error(index.string(), std::string("not valid JSON: ") + e.what());
    }
    if (!j.is_object() || !j.contains("weight_map") || !j["weight_map"].is_object())
      throw Error(index.string(), "has no \"weight_map\" object");
    for (auto it = j["weight_map"].begin(); it != j["weight_map"].end(); ++it) {
      if (!it.value().is_string())
        throw Error(index.string(), "weight_map entry " + it.key() + " is not a file name");
      const std::string file = it.value().get<std::string>();
      if (file.find('/') != std::string::npos || file == "..")
        throw Error(index.string(), "weight_map names a file outside the folder: " + file);
      out[it.key()] = dir / file;
    }
    return out;
  }
  if (!fs::exists(single))
    throw Error(dir.string(),
                "has neither model.safetensors nor model.safetensors.index.json (only safetensors "
                "checkpoints are read)");
  MappedSafeTensors st(single);  // header only: the names
  for (const auto& [name, t] : st.tensors()) out[name] = single;
  return out;
}

// Fills every parameter of `net` from `files` (name -> safetensors file), one file mapped at a
// time, one tensor copied at a time. Embedding and output rows beyond the checkpoint's are
// initialised by initialise_extra_rows. `where_names` names the file that lists the tensors.
void load_from_files(LlamaNet& net, const std::map<std::string, fs::path>& files,
                     const std::string& where_names, int64_t checkpoint_vocab, uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto params = net->named_parameters(true);
  std::map<fs::path, std::vector<std::string>> by_file;
  for (const auto& p : params) {
    auto it = files.find(p.key());
    if (it == files.end()) throw Error(where_names, "missing tensor " + p.key());
    by_file[it->second].push_back(p.key());
  }
  // Names the model does not have: an error (another architecture), except tensors that
  // transformers versions wrote as buffers (rotary inverse frequencies) and a tied lm_head.
  for (const auto& [name, file] : files) {
    if (params.contains(name)) continue;
    const bool derived = name.find("rotary_emb.inv_freq") != std::string::npos;
    const bool tied_head = name == "lm_head.weight" && net->config.tie_embeddings;
    if (!derived && !tied_head)
      throw Error(file.string(),
                  "unexpected tensor " + name + " (the checkpoint does not match this model)");
  }
  for (const auto& [file, names] : by_file) {
    const MappedSafeTensors st(file);
    for (const std::string& name : names) {
      auto it = st.tensors().find(name);
      if (it == st.tensors().end())
        throw Error(file.string(), "missing tensor " + name + " (listed in " + where_names + ")");
      torch::Tensor& dst = params[name];
      const bool rows = name == "model.embed_tokens.weight" || name == "lm_head.weight";
      if (rows && it->second.shape.size() == 2 && it->second.shape[0] != checkpoint_vocab)
        throw Error(file.string(),
                    "tensor " + name + " has " + std::to_string(it->second.shape[0]) +
                        " rows, config.json says vocab_size " + std::to_string(checkpoint_vocab));
      copy_into(dst, it->second, file.string(), name, rows);
      st.release(it->second);
      if (rows)
        initialise_extra_rows(dst, checkpoint_vocab, seed + (name == "lm_head.weight" ? 1 : 0));
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// WorldModel.

WorldModel::WorldModel(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
WorldModel::~WorldModel() = default;
WorldModel::WorldModel(WorldModel&&) noexcept = default;
WorldModel& WorldModel::operator=(WorldModel&&) noexcept = default;

WorldModel WorldModel::create(const WorldModelConfig& config, const ModelOptions& options,
                              uint64_t seed) {
  return WorldModel(make_impl(LlamaNet(config, torch::TensorOptions(), true, seed), options));
}

WorldModel WorldModel::load(const fs::path& weights, const ModelOptions& options) {
  const std::string where = weights.string();
  const MappedSafeTensors st(weights);
  const WorldModelConfig config = world_model_config_from_metadata(st.metadata(), where);
  const auto dtype = parse_dtype_option(options.dtype);
  LlamaNet net(config, torch::TensorOptions(dtype == torch::kHalf ? torch::kFloat : dtype), false);
  std::map<std::string, fs::path> files;
  for (const auto& [name, t] : st.tensors()) files[name] = weights;
  load_from_files(net, files, where, config.vocab_size, 0);
  auto impl = make_impl(net, options);
  impl->metadata = st.metadata();
  return WorldModel(impl);
}

WorldModel WorldModel::load_hf(const fs::path& dir, const ModelOptions& options,
                               const WorldModelConfig* target, uint64_t seed) {
  const fs::path config_json = dir / "config.json";
  if (!fs::exists(config_json))
    throw Error(dir.string(), "is not a Hugging Face model folder (no config.json)");
  const WorldModelConfig hf = world_model_config_from_hf(config_json);
  WorldModelConfig config = hf;
  if (target) {
    target->validate(target->name);
    // The checkpoint must be the target's decoder, with the target's vocabulary extending the
    // checkpoint's text rows.
    WorldModelConfig widened = hf;
    widened.vocab_size = target->vocab_size;
    const std::string key = widened.decoder_difference(*target);
    if (!key.empty()) {
      const auto a = nlohmann::json::parse(hf.to_json()),
                 b = nlohmann::json::parse(target->to_json());
      const std::string top = key.substr(0, key.find('.'));
      throw Error(config_json.string(),
                  "the checkpoint is not a " + target->name + " decoder: " + key + " is " +
                      a[top].dump() + " in the checkpoint, " + b[top].dump() + " in the config");
    }
    if (target->vocab.text_tokens != hf.vocab_size)
      throw Error(config_json.string(),
                  "the checkpoint has " + std::to_string(hf.vocab_size) + " text tokens, config " +
                      target->name +
                      " expects vocab.text_tokens = " + std::to_string(target->vocab.text_tokens));
    config = *target;
  }
  const auto dtype = parse_dtype_option(options.dtype);
  // Created uninitialised in the final dtype (CPU), so an 8B model never exists in float32.
  LlamaNet net(config, torch::TensorOptions(dtype == torch::kHalf ? torch::kFloat : dtype), false);
  const auto files = hf_weight_files(dir);
  const fs::path index = dir / "model.safetensors.index.json";
  load_from_files(net, files, (fs::exists(index) ? index : dir / "model.safetensors").string(),
                  hf.vocab_size, seed);
  auto impl = make_impl(net, options);
  impl->metadata["source"] = fs::absolute(dir).string();
  return WorldModel(impl);
}

const WorldModelConfig& WorldModel::config() const {
  return impl_->net->config;
}
const std::map<std::string, std::string>& WorldModel::metadata() const {
  return impl_->metadata;
}
int64_t WorldModel::parameter_count() const {
  return impl_->net->parameter_count();
}
void WorldModel::set_spatial_attention(bool on) {
  impl_->net->config.spatial_attention = on;
}

void WorldModel::save(const fs::path& path, const std::map<std::string, std::string>& extra,
                      const std::string& dtype) const {
  const auto dt = parse_dtype_option(dtype);
  const DType file_dtype = dt == torch::kBFloat16 ? DType::BF16
                           : dt == torch::kHalf   ? DType::F16
                                                  : DType::F32;
  std::map<std::string, std::string> meta = impl_->metadata;
  for (const auto& [k, v] : extra) meta[k] = v;
  write_safetensors(path, world_model_weights(impl_->net, file_dtype, meta));
}

Matrix WorldModel::forward_logits(const TokenSequence& sequence) const {
  sequence.validate(config(), "token sequence");
  if (sequence.size() == 0) return {};
  torch::InferenceMode guard;
  return to_matrix(impl_->net->logits(run(*impl_, sequence, 0, nullptr)));
}

Matrix WorldModel::scene_query_logits(const TokenSequence& context) const {
  require_scene_layout(config(), true);
  TokenSequence s = context;
  s.append_queries(config().vocab.query_begin, config().tokens_per_scene());
  s.validate(config(), "token sequence");
  torch::InferenceMode guard;
  const auto hidden = run(*impl_, s, 0, nullptr);
  const int64_t S = config().tokens_per_scene();
  return to_matrix(impl_->net->logits(hidden.narrow(0, hidden.size(0) - S, S)));
}

Generation WorldModel::start(const TokenSequence& prompt) const {
  auto impl = std::make_unique<Generation::Impl>();
  impl->model = impl_;
  Generation g(std::move(impl));
  if (prompt.size() > 0) {
    prompt.validate(config(), "prompt");
    torch::InferenceMode guard;
    g.impl_->sequence = prompt;
    const auto hidden = run(*impl_, prompt, 0, &g.impl_->cache);
    g.impl_->last_logits = to_vector(impl_->net->logits(hidden[hidden.size(0) - 1]));
  }
  return g;
}

WorldModel WorldModelAccess::wrap(LlamaNet net, const ModelOptions& options) {
  // Shares the parameters (no copy), so the network must already be where `options` say: a
  // conversion here would silently move the trainer's parameters.
  const auto p = net->parameters().front();
  if (p.device() != parse_device(options.device) ||
      p.scalar_type() != parse_dtype_option(options.dtype))
    throw Error("world model", "the network is on " + p.device().str() + " in " +
                                   std::string(c10::toString(p.scalar_type())) +
                                   ", the options ask for " + options.device + " " + options.dtype);
  return WorldModel(make_impl(net, options));
}

LlamaNet WorldModelAccess::net(const WorldModel& model) {
  return model.impl_->net;
}

// ---------------------------------------------------------------------------------------------
// Generation.

Generation::Generation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Generation::~Generation() = default;
Generation::Generation(Generation&&) noexcept = default;
Generation& Generation::operator=(Generation&&) noexcept = default;

const TokenSequence& Generation::sequence() const {
  return impl_->sequence;
}
const std::vector<float>& Generation::last_logits() const {
  return impl_->last_logits;
}

namespace {
// Runs the tokens of `g.sequence` from `from` through the model with the cache; updates the
// last logits; returns the new tokens' hidden states (T, d).
torch::Tensor advance(Generation::Impl& g, size_t from) {
  g.sequence.validate(g.model->net->config, "generation");
  const auto hidden = run(*g.model, g.sequence, from, &g.cache);
  g.last_logits = to_vector(g.model->net->logits(hidden[hidden.size(0) - 1]));
  return hidden;
}

// Drops tokens [length, end) from the sequence and the cache (no recomputation).
void cut(Generation::Impl& g, size_t length) {
  TokenSequence& s = g.sequence;
  s.ids.resize(length);
  s.positions.resize(length);
  s.block.resize(length);
  s.query.resize(length);
  s.next_position = 0;
  s.next_block = 0;
  for (size_t i = 0; i < length; ++i) {
    if (!s.query[i]) s.next_position = std::max(s.next_position, s.positions[i] + 1);
    s.next_block = std::max(s.next_block, s.block[i] + 1);
  }
  g.cache.truncate(int64_t(length));
}
}  // namespace

void Generation::feed(const std::vector<int32_t>& ids) {
  if (ids.empty()) return;
  torch::InferenceMode guard;
  const size_t from = impl_->sequence.size();
  impl_->sequence.append(ids);
  advance(*impl_, from);
}

void Generation::feed_scene(const std::vector<int32_t>& codes) {
  const WorldModelConfig& c = impl_->model->net->config;
  require_scene_layout(c, false);
  if (int(codes.size()) != c.tokens_per_scene())
    throw Error("feed_scene", "a scene has " + std::to_string(c.tokens_per_scene()) +
                                  " tokens, got " + std::to_string(codes.size()));
  std::vector<int32_t> ids(codes.size());
  for (size_t i = 0; i < codes.size(); ++i) {
    if (codes[i] < 0 || codes[i] >= c.vocab.scene_codes)
      throw Error("feed_scene", "code " + std::to_string(codes[i]) + " at token " +
                                    std::to_string(i) + " is outside [0, " +
                                    std::to_string(c.vocab.scene_codes) + ")");
    ids[i] = c.vocab.scene_begin + codes[i];
  }
  torch::InferenceMode guard;
  const size_t from = impl_->sequence.size();
  impl_->sequence.append_scene(ids);
  advance(*impl_, from);
}

std::vector<int32_t> Generation::predict_scene(SceneGeneration mode, Sampler& sampler) {
  const WorldModelConfig& c = impl_->model->net->config;
  require_scene_layout(c, mode == SceneGeneration::Queries);
  if (impl_->last_logits.empty())
    throw Error("predict_scene", "feed a context (ending with <occ>) first");
  const int S = c.tokens_per_scene(), K = c.vocab.scene_codes;
  torch::InferenceMode guard;
  const size_t start = impl_->sequence.size();
  std::vector<int32_t> codes(static_cast<size_t>(S));
  if (mode == SceneGeneration::Queries) {
    // Algorithm 1: S queries in one pass; row i scores scene token i over the scene codes.
    impl_->sequence.append_queries(c.vocab.query_begin, S);
    impl_->sequence.validate(c, "generation");
    const auto hidden = run(*impl_->model, impl_->sequence, start, &impl_->cache);  // (S, d)
    const auto logits =
        range_logits(*impl_->model, hidden, c.vocab.scene_begin, c.vocab.scene_begin + K)
            .to(torch::kCPU)
            .contiguous();  // (S, K)
    const float* p = logits.data_ptr<float>();
    for (int i = 0; i < S; ++i) codes[size_t(i)] = sampler.pick(p + int64_t(i) * K, 0, K);
    cut(*impl_, start);  // the queries leave the cache; the scene takes their positions
  } else {
    // One token per pass, each code from the previous position's logits. The tokens join one
    // block as they come, so each sees the block's earlier tokens only (a growing cache).
    const int32_t block = impl_->sequence.next_block++;
    for (int i = 0; i < S; ++i) {
      const int32_t code =
          sampler.pick(impl_->last_logits.data(), c.vocab.scene_begin, c.vocab.scene_begin + K) -
          c.vocab.scene_begin;
      codes[size_t(i)] = code;
      TokenSequence& s = impl_->sequence;
      s.ids.push_back(c.vocab.scene_begin + code);
      s.positions.push_back(s.next_position++);
      s.block.push_back(block);
      s.query.push_back(0);
      advance(*impl_, s.size() - 1);
    }
    // Without spatial attention that cache is exactly the scene fed as a block. With it, the
    // block's tokens must see each other: feed the finished scene again as one block.
    if (!c.spatial_attention) return codes;
    cut(*impl_, start);
  }
  feed_scene(codes);
  return codes;
}

std::vector<int32_t> Generation::generate(int max_tokens, const std::vector<int32_t>& stop_ids,
                                          Sampler& sampler, int32_t begin, int32_t end) {
  const int32_t V = impl_->model->net->config.vocab_size;
  if (end == 0) end = V;
  if (begin < 0 || end > V || begin >= end)
    throw Error("generate", "id range [" + std::to_string(begin) + ", " + std::to_string(end) +
                                ") is not inside the vocabulary of " + std::to_string(V));
  if (impl_->last_logits.empty()) throw Error("generate", "feed a prompt first");
  std::vector<int32_t> out;
  for (int n = 0; n < max_tokens; ++n) {
    const int32_t id = sampler.pick(impl_->last_logits.data(), begin, end);
    out.push_back(id);
    feed({id});
    if (std::find(stop_ids.begin(), stop_ids.end(), id) != stop_ids.end()) break;
  }
  return out;
}

void Generation::truncate(size_t length) {
  const TokenSequence& s = impl_->sequence;
  if (length > s.size())
    throw Error("truncate", "the sequence has only " + std::to_string(s.size()) + " tokens");
  if (length == s.size()) return;
  if (length > 0 && s.block[length] >= 0 && s.block[length - 1] == s.block[length])
    throw Error("truncate", "length " + std::to_string(length) + " cuts block " +
                                std::to_string(s.block[length]));
  torch::InferenceMode guard;
  if (length == 0) {
    cut(*impl_, 0);
    impl_->last_logits.clear();
    return;
  }
  // The logits after the new last token: feed its unit (the token, or its whole block) again.
  size_t unit = length - 1;
  if (s.block[unit] >= 0)
    while (unit > 0 && s.block[unit - 1] == s.block[length - 1]) --unit;
  const TokenSequence tail = slice(s, unit);
  cut(*impl_, unit);
  TokenSequence& seq = impl_->sequence;
  for (size_t i = 0; i < length - unit; ++i) {
    seq.ids.push_back(tail.ids[i]);
    seq.positions.push_back(tail.positions[i]);
    seq.block.push_back(tail.block[i]);
    seq.query.push_back(tail.query[i]);
    if (!tail.query[i]) seq.next_position = std::max(seq.next_position, tail.positions[i] + 1);
    seq.next_block = std::max(seq.next_block, tail.block[i] + 1);
  }
  advance(*impl_, unit);
}

Generation Generation::clone() const {
  auto impl = std::make_unique<Impl>();
  impl->model = impl_->model;
  {
    torch::InferenceMode guard;
    impl->cache = impl_->cache.clone();
  }
  impl->sequence = impl_->sequence;
  impl->last_logits = impl_->last_logits;
  return Generation(std::move(impl));
}

}  // namespace occ::model
