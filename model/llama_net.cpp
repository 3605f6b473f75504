// The world model's LLaMA decoder (model/internal/llama_net.h): RMSNorm, RoPE, GQA attention over
// the spatial rule, SwiGLU, the KV cache and weight-file IO.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "scenes/error.h"

namespace occ::model {

// ---------------------------------------------------------------------------------------------
// Layout.

namespace {
void check_batch(const std::vector<const TokenSequence*>& sequences) {
  if (sequences.empty()) throw Error("batch", "no sequences");
  for (const TokenSequence* s : sequences)
    if (s->size() != sequences.front()->size())
      throw Error("batch", "sequences of " + std::to_string(sequences.front()->size()) + " and " +
                               std::to_string(s->size()) + " tokens: pad them to one length first");
}

template <typename T>
torch::Tensor stack_field(const std::vector<const TokenSequence*>& sequences,
                          const std::vector<T> TokenSequence::*field, torch::ScalarType dtype,
                          const torch::Device& device) {
  const int64_t B = int64_t(sequences.size()), T_ = int64_t(sequences.front()->size());
  auto out = torch::empty({B, T_}, torch::kLong);
  auto* p = out.data_ptr<int64_t>();
  for (int64_t b = 0; b < B; ++b) {
    const std::vector<T>& v = sequences[size_t(b)]->*field;
    for (int64_t t = 0; t < T_; ++t) p[b * T_ + t] = int64_t(v[size_t(t)]);
  }
  return out.to(device, dtype);
}
}  // namespace

AttentionLayout make_layout(const std::vector<const TokenSequence*>& sequences,
                            const torch::Device& device) {
  check_batch(sequences);
  return {stack_field(sequences, &TokenSequence::positions, torch::kLong, device),
          stack_field(sequences, &TokenSequence::block, torch::kLong, device),
          stack_field(sequences, &TokenSequence::query, torch::kBool, device)};
}

torch::Tensor make_ids(const std::vector<const TokenSequence*>& sequences,
                       const torch::Device& device) {
  check_batch(sequences);
  return stack_field(sequences, &TokenSequence::ids, torch::kLong, device);
}

// ---------------------------------------------------------------------------------------------
// RoPE.

torch::Tensor rope_inverse_frequencies(const WorldModelConfig& config) {
  const int64_t hd = config.resolved_head_dim();
  std::vector<float> inv(size_t(hd / 2));
  for (int64_t i = 0; i < hd / 2; ++i)
    inv[size_t(i)] = float(1.0 / std::pow(double(config.rope_theta), double(2 * i) / double(hd)));
  const RopeScaling& rs = config.rope_scaling;
  if (rs.type == "llama3") {
    // Hugging Face's _compute_llama3_parameters: keep short wavelengths, divide long ones by
    // `factor`, interpolate between.
    const double low_wavelen = rs.original_max_positions / rs.low_freq_factor;
    const double high_wavelen = rs.original_max_positions / rs.high_freq_factor;
    for (float& f : inv) {
      const double wavelen = 2 * M_PI / f;
      if (wavelen < high_wavelen) continue;
      if (wavelen > low_wavelen) {
        f = float(f / rs.factor);
        continue;
      }
      const double smooth = (rs.original_max_positions / wavelen - rs.low_freq_factor) /
                            (rs.high_freq_factor - rs.low_freq_factor);
      f = float((1 - smooth) * f / rs.factor + smooth * f);
    }
  }
  return torch::tensor(inv, torch::kFloat);
}

RopeTables rope_tables(const torch::Tensor& positions, const torch::Tensor& inv_freq,
                       torch::ScalarType dtype) {
  const auto freqs =
      positions.to(torch::kFloat).unsqueeze(-1) * inv_freq.to(positions.device()).view({1, 1, -1});
  const auto emb = torch::cat({freqs, freqs}, -1).unsqueeze(1);  // (B, 1, T, hd)
  return {emb.cos().to(dtype), emb.sin().to(dtype)};
}

torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& rope) {
  const int64_t half = x.size(-1) / 2;
  const auto x1 = x.narrow(-1, 0, half), x2 = x.narrow(-1, half, half);
  const auto rotated = torch::cat({-x2, x1}, -1);
  // Under autocast q and k come out of their projections in bf16 while the tables follow the
  // float32 residual stream: rotate in q's dtype, so attention's matmuls stay bf16 too.
  if (rope.cos.scalar_type() != x.scalar_type())
    return x * rope.cos.to(x.scalar_type()) + rotated * rope.sin.to(x.scalar_type());
  return x * rope.cos + rotated * rope.sin;
}

// ---------------------------------------------------------------------------------------------
// KV cache.

namespace {
// Grows `buffer` (dimension `dim` holds the tokens) to hold `needed` tokens, keeping `valid`.
void reserve(torch::Tensor& buffer, int64_t dim, int64_t valid, int64_t needed,
             const torch::Tensor& like) {
  const int64_t have = buffer.defined() ? buffer.size(dim) : 0;
  if (needed <= have) return;
  const int64_t capacity = std::max<int64_t>({needed, 2 * have, 64});
  auto sizes = like.sizes().vec();
  sizes[size_t(dim)] = capacity;
  auto grown = torch::empty(sizes, like.options());
  if (valid > 0) grown.narrow(dim, 0, valid).copy_(buffer.narrow(dim, 0, valid));
  buffer = grown;
}
}  // namespace

std::pair<torch::Tensor, torch::Tensor> KVCache::append(size_t layer, const torch::Tensor& k_new,
                                                        const torch::Tensor& v_new) {
  if (k.size() <= layer) {
    k.resize(layer + 1);
    v.resize(layer + 1);
  }
  const int64_t T = k_new.size(2);
  reserve(k[layer], 2, length, length + T, k_new);
  reserve(v[layer], 2, length, length + T, v_new);
  k[layer].narrow(2, length, T).copy_(k_new);
  v[layer].narrow(2, length, T).copy_(v_new);
  return {k[layer].narrow(2, 0, length + T), v[layer].narrow(2, 0, length + T)};
}

void KVCache::commit(const AttentionLayout& layout) {
  const int64_t T = layout.block.size(1);
  reserve(block, 1, length, length + T, layout.block);
  reserve(query, 1, length, length + T, layout.query);
  block.narrow(1, length, T).copy_(layout.block);
  query.narrow(1, length, T).copy_(layout.query);
  length += T;
}

void KVCache::truncate(int64_t n) {
  if (n < 0 || n > length)
    throw Error("KV cache",
                "cannot truncate " + std::to_string(length) + " tokens to " + std::to_string(n));
  length = n;
}

KVCache KVCache::clone() const {
  KVCache c;
  c.length = length;
  auto copy = [&](const torch::Tensor& t, int64_t dim) {
    return t.defined() ? t.narrow(dim, 0, length).clone() : torch::Tensor();
  };
  for (const auto& t : k) c.k.push_back(copy(t, 2));
  for (const auto& t : v) c.v.push_back(copy(t, 2));
  c.block = copy(block, 1);
  c.query = copy(query, 1);
  return c;
}

// ---------------------------------------------------------------------------------------------
// Modules.

RMSNormImpl::RMSNormImpl(int64_t dim, double eps_, const torch::TensorOptions& options)
    : eps(eps_) {
  weight = register_parameter("weight", torch::ones({dim}, options));
}

torch::Tensor RMSNormImpl::forward(const torch::Tensor& x) {
  // As Hugging Face: normalise in float32, cast back, then scale.
  const auto xf = x.to(torch::kFloat);
  const auto normed = xf * torch::rsqrt(xf.pow(2).mean(-1, true) + eps);
  return weight * normed.to(x.scalar_type());
}

LoraAdapterImpl::LoraAdapterImpl(int64_t in, int64_t out, int rank, float alpha)
    : scale(alpha / float(rank)) {
  if (rank <= 0) throw Error("LoRA", "rank must be positive, got " + std::to_string(rank));
  // A as nn.Linear's default (kaiming-uniform, a = sqrt(5): bound 1 / sqrt(in)), B zero: the
  // adapted layer starts equal to the base one.
  const double bound = 1.0 / std::sqrt(double(in));
  a = register_parameter("a", torch::empty({rank, in}).uniform_(-bound, bound));
  b = register_parameter("b", torch::zeros({out, rank}));
}

torch::Tensor LoraAdapterImpl::forward(const torch::Tensor& x) {
  const auto dt = x.scalar_type();  // float32 adapters on bf16 base weights
  return torch::nn::functional::linear(torch::nn::functional::linear(x, a.to(dt)), b.to(dt)) *
         scale;
}

LlamaLinearImpl::LlamaLinearImpl(int64_t in, int64_t out, const torch::TensorOptions& options) {
  weight = register_parameter("weight", torch::empty({out, in}, options));
}

torch::Tensor LlamaLinearImpl::forward(const torch::Tensor& x) {
  auto y = torch::nn::functional::linear(x, weight);
  if (lora) y = y + lora->forward(x);
  return y;
}

void LlamaLinearImpl::add_lora(int rank, float alpha) {
  if (lora) throw Error("LoRA", "the layer already has an adapter");
  // Adapters train in float32 whatever the base weights are (autocast casts at use).
  lora = register_module("lora", LoraAdapter(weight.size(1), weight.size(0), rank, alpha));
  lora->to(weight.device());
}

void LlamaLinearImpl::merge_lora() {
  if (!lora) return;
  torch::NoGradGuard no_grad;
  weight.add_((torch::matmul(lora->b.to(torch::kFloat), lora->a.to(torch::kFloat)) * lora->scale)
                  .to(weight.scalar_type()));
  drop_lora();
}

void LlamaLinearImpl::drop_lora() {
  if (!lora) return;
  unregister_module("lora");
  lora = nullptr;
}

LlamaAttentionImpl::LlamaAttentionImpl(const WorldModelConfig& c, const torch::TensorOptions& o)
    : heads(c.heads), kv_heads(c.kv_heads), head_dim(c.resolved_head_dim()) {
  q_proj = register_module("q_proj", LlamaLinear(c.dim, heads * head_dim, o));
  k_proj = register_module("k_proj", LlamaLinear(c.dim, kv_heads * head_dim, o));
  v_proj = register_module("v_proj", LlamaLinear(c.dim, kv_heads * head_dim, o));
  o_proj = register_module("o_proj", LlamaLinear(heads * head_dim, c.dim, o));
}

torch::Tensor LlamaAttentionImpl::forward(const torch::Tensor& x, const LayerInputs& in,
                                          size_t layer_index) {
  const int64_t B = x.size(0), T = x.size(1);
  auto q = q_proj(x).view({B, T, heads, head_dim}).transpose(1, 2);     // (B, H, T, hd)
  auto k = k_proj(x).view({B, T, kv_heads, head_dim}).transpose(1, 2);  // (B, Hkv, T, hd)
  auto v = v_proj(x).view({B, T, kv_heads, head_dim}).transpose(1, 2);
  q = apply_rope(q, in.rope);
  k = apply_rope(k, in.rope);
  if (in.cache) std::tie(k, v) = in.cache->append(layer_index, k, v);  // (B, Hkv, P + T, hd)
  if (kv_heads != heads) {
    // Grouped-query attention: head h reads key/value head h / (H / Hkv) (Hugging Face repeat_kv).
    const int64_t rep = heads / kv_heads, Tk = k.size(2);
    k = k.unsqueeze(2).expand({B, kv_heads, rep, Tk, head_dim}).reshape({B, heads, Tk, head_dim});
    v = v.unsqueeze(2).expand({B, kv_heads, rep, Tk, head_dim}).reshape({B, heads, Tk, head_dim});
  }
  // Under autocast the projections come out in bf16 while k, v from a float cache might not:
  // attention takes one dtype.
  if (k.scalar_type() != q.scalar_type()) k = k.to(q.scalar_type());
  if (v.scalar_type() != q.scalar_type()) v = v.to(q.scalar_type());
  auto out = chunked_attention(q.contiguous(), k.contiguous(), v.contiguous(), in.mask,
                               in.chunk);  // (B, H, T, hd)
  return o_proj(out.transpose(1, 2).reshape({B, T, heads * head_dim}));
}

LlamaMlpImpl::LlamaMlpImpl(const WorldModelConfig& c, const torch::TensorOptions& o) {
  gate_proj = register_module("gate_proj", LlamaLinear(c.dim, c.ffn_dim, o));
  up_proj = register_module("up_proj", LlamaLinear(c.dim, c.ffn_dim, o));
  down_proj = register_module("down_proj", LlamaLinear(c.ffn_dim, c.dim, o));
}

torch::Tensor LlamaMlpImpl::forward(const torch::Tensor& x) {
  return down_proj(torch::silu(gate_proj(x)) * up_proj(x));
}

LlamaDecoderLayerImpl::LlamaDecoderLayerImpl(const WorldModelConfig& c,
                                             const torch::TensorOptions& o) {
  input_layernorm = register_module("input_layernorm", RMSNorm(c.dim, c.norm_eps, o));
  self_attn = register_module("self_attn", LlamaAttention(c, o));
  post_attention_layernorm =
      register_module("post_attention_layernorm", RMSNorm(c.dim, c.norm_eps, o));
  mlp = register_module("mlp", LlamaMlp(c, o));
}

torch::Tensor LlamaDecoderLayerImpl::forward(const torch::Tensor& x, const LayerInputs& in,
                                             size_t layer_index) {
  auto h = x + self_attn(input_layernorm(x), in, layer_index);
  return h + mlp(post_attention_layernorm(h));
}

LlamaEmbeddingImpl::LlamaEmbeddingImpl(int64_t vocab, int64_t dim,
                                       const torch::TensorOptions& options) {
  weight = register_parameter("weight", torch::empty({vocab, dim}, options));
}

torch::Tensor LlamaEmbeddingImpl::forward(const torch::Tensor& ids) {
  return torch::embedding(weight, ids);
}

LlamaBodyImpl::LlamaBodyImpl(const WorldModelConfig& c, const torch::TensorOptions& o) {
  embed_tokens = register_module("embed_tokens", LlamaEmbedding(c.vocab_size, c.dim, o));
  layers = register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) layers->push_back(LlamaDecoderLayer(c, o));
  norm = register_module("norm", RMSNorm(c.dim, c.norm_eps, o));
}

LlamaNetImpl::LlamaNetImpl(const WorldModelConfig& c, const torch::TensorOptions& options,
                           bool initialise_weights, uint64_t seed)
    : config(c) {
  config.validate("world-model config " + c.name);
  model = register_module("model", LlamaBody(c, options));
  if (!c.tie_embeddings)
    lm_head = register_module("lm_head", LlamaLinear(c.dim, c.vocab_size, options));
  inv_freq = rope_inverse_frequencies(c);
  if (initialise_weights) initialise(seed);
}

void LlamaNetImpl::initialise(uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto gen = at::detail::createCPUGenerator(seed);
  for (auto& p : named_parameters(true)) {
    const std::string& name = p.key();
    torch::Tensor& t = p.value();
    if (name.size() >= 7 && name.compare(name.size() - 7, 7, ".lora.a") == 0)
      continue;  // adapters keep theirs
    if (name.size() >= 7 && name.compare(name.size() - 7, 7, ".lora.b") == 0) continue;
    if (t.dim() == 1) {
      t.fill_(1.0);  // RMSNorm gains
      continue;
    }
    // Drawn on the CPU in float32 so a seed gives the same network on every device and dtype.
    auto w = torch::empty(t.sizes(), torch::kFloat);
    w.normal_(0.0, double(config.init_std), gen);
    t.copy_(w);
  }
}

torch::Tensor LlamaNetImpl::forward_hidden(const torch::Tensor& ids, const AttentionLayout& layout,
                                           KVCache* cache) {
  if (ids.dim() != 2 || layout.positions.sizes() != ids.sizes() ||
      layout.block.sizes() != ids.sizes() || layout.query.sizes() != ids.sizes())
    throw Error("world model", "ids and layout must all be (B, T)");
  auto x = model->embed_tokens(ids);  // (B, T, d)
  LayerInputs in;
  in.rope = rope_tables(layout.positions, inv_freq, x.scalar_type());
  in.chunk = config.attention_chunk;
  in.cache = cache;
  in.mask.spatial = config.spatial_attention;
  in.mask.row_block = layout.block;
  if (cache && cache->length > 0) {
    if (cache->block.size(0) != ids.size(0))
      throw Error("world model", "the cache holds another batch size");
    in.mask.key_block = torch::cat({cache->block.narrow(1, 0, cache->length), layout.block}, 1);
    in.mask.key_query = torch::cat({cache->query.narrow(1, 0, cache->length), layout.query}, 1);
  } else {
    in.mask.key_block = layout.block;
    in.mask.key_query = layout.query;
  }
  for (size_t i = 0; i < model->layers->size(); ++i)
    x = model->layers[i]->as<LlamaDecoderLayer>()->forward(x, in, i);
  if (cache) cache->commit(layout);
  return model->norm(x);
}

torch::Tensor LlamaNetImpl::logits(const torch::Tensor& hidden) {
  const torch::Tensor& w = lm_head ? lm_head->weight : model->embed_tokens->weight;
  return torch::nn::functional::linear(hidden, w).to(torch::kFloat);
}

KVCache LlamaNetImpl::empty_cache() const {
  return KVCache{};
}

int64_t LlamaNetImpl::parameter_count() {
  int64_t n = 0;
  for (const auto& p : parameters(true)) n += p.numel();
  return n;
}

std::vector<std::pair<std::string, LlamaLinear>> LlamaNetImpl::linears(
    const std::vector<std::string>& short_names) {
  static const char* const known[] = {"q_proj",    "k_proj",  "v_proj",   "o_proj",
                                      "gate_proj", "up_proj", "down_proj"};
  for (const std::string& n : short_names)
    if (std::find(std::begin(known), std::end(known), n) == std::end(known))
      throw Error("world model",
                  "no linear layer \"" + n +
                      "\" (known: q_proj, k_proj, v_proj, o_proj, gate_proj, up_proj, down_proj)");
  std::vector<std::pair<std::string, LlamaLinear>> out;
  for (size_t i = 0; i < model->layers->size(); ++i) {
    auto layer = model->layers[i]->as<LlamaDecoderLayer>();
    const std::string prefix = "model.layers." + std::to_string(i) + ".";
    struct Named {
      const char* name;
      const char* parent;
      LlamaLinear linear;
    };
    const Named all[] = {{"q_proj", "self_attn", layer->self_attn->q_proj},
                         {"k_proj", "self_attn", layer->self_attn->k_proj},
                         {"v_proj", "self_attn", layer->self_attn->v_proj},
                         {"o_proj", "self_attn", layer->self_attn->o_proj},
                         {"gate_proj", "mlp", layer->mlp->gate_proj},
                         {"up_proj", "mlp", layer->mlp->up_proj},
                         {"down_proj", "mlp", layer->mlp->down_proj}};
    for (const Named& n : all)
      if (std::find(short_names.begin(), short_names.end(), n.name) != short_names.end())
        out.push_back({prefix + n.parent + "." + n.name, n.linear});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Weight files.

SafeTensors world_model_weights(LlamaNet& net, DType float_dtype,
                                const std::map<std::string, std::string>& extra) {
  SafeTensors st;
  for (const auto& p : net->named_parameters(true))
    if (p.key().find(".lora.") == std::string::npos)
      st.tensors[p.key()] = tensor_to_data(p.value(), float_dtype);
  st.metadata = extra;
  st.metadata["format"] = kWorldModelFormat;
  st.metadata["format_version"] = std::to_string(kWorldModelFormatVersion);
  st.metadata["config"] = net->config.to_json();
  return st;
}

WorldModelConfig world_model_config_from_metadata(
    const std::map<std::string, std::string>& metadata, const std::string& where) {
  auto get = [&](const char* key) {
    auto it = metadata.find(key);
    if (it == metadata.end())
      throw Error(
          where, std::string("not a world-model weight file: __metadata__ has no \"") + key + "\"");
    return it->second;
  };
  if (get("format") != kWorldModelFormat)
    throw Error(where, "__metadata__ format is \"" + get("format") + "\", expected \"" +
                           kWorldModelFormat + "\"");
  if (get("format_version") != std::to_string(kWorldModelFormatVersion))
    throw Error(where, "format_version " + get("format_version") +
                           " is not supported (this build reads " +
                           std::to_string(kWorldModelFormatVersion) + ")");
  return WorldModelConfig::from_json(get("config"), where + " (__metadata__ config)");
}

LlamaNet load_world_model_weights(const SafeTensors& st, const std::string& where) {
  const WorldModelConfig config = world_model_config_from_metadata(st.metadata, where);
  LlamaNet net(config);
  load_module_state(*net, st, where);
  return net;
}

torch::Device parse_device(const std::string& device) {
  try {
    torch::Device d(device);
    if (d.is_cuda() && !torch::cuda::is_available())
      throw Error("--device " + device, "CUDA is not available in this build or on this machine");
    if (!d.is_cpu() && !d.is_cuda())
      throw Error("--device " + device, "only cpu and cuda devices are supported");
    return d;
  } catch (const c10::Error&) {
    throw Error("--device " + device, "not a device (cpu, cuda, cuda:N)");
  }
}

torch::ScalarType parse_dtype_option(const std::string& dtype) {
  if (dtype == "float32" || dtype == "fp32") return torch::kFloat;
  if (dtype == "bfloat16" || dtype == "bf16") return torch::kBFloat16;
  if (dtype == "float16" || dtype == "fp16") return torch::kHalf;
  throw Error("--dtype " + dtype, "not a dtype (float32, bfloat16, float16)");
}

}  // namespace occ::model
