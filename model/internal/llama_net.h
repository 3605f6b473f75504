// The world model's LLaMA decoder in libtorch (private to model/ and its trainer: torch types
// never leave model/ through a public header). Module names follow Hugging Face, so
// named_parameters() yields "model.embed_tokens.weight",
// "model.layers.{i}.self_attn.q_proj.weight",
// ..., "lm_head.weight" (FACTS.md section 8) and a checkpoint loads by name.
// Shapes: B batch, T tokens fed now, P tokens in the cache before them (keys: P + T), d model
// width, H heads, Hkv key/value heads, hd head width, V vocabulary.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <torch/nn.h>

#include "model/safetensors.h"
#include "model/world_model.h"
#include "model/world_model_config.h"

namespace occ::model {

// Per-token structure for attention and RoPE, on the model's device (see TokenSequence).
struct AttentionLayout {
  torch::Tensor positions;  // (B, T) int64 rotary positions
  torch::Tensor block;      // (B, T) int64: -1 causal, else the token's block id
  torch::Tensor query;      // (B, T) bool: scene queries, hidden from other blocks
};
// Stacks sequences of equal length into ids (B, T) int64 and their layout. Sequences of a batch
// that differ in length must be padded first (append causal padding tokens at the end: nothing
// before them sees them, so they only need to be left out of the loss).
AttentionLayout make_layout(const std::vector<const TokenSequence*>& sequences,
                            const torch::Device& device);
torch::Tensor make_ids(const std::vector<const TokenSequence*>& sequences,
                       const torch::Device& device);

// The attention rule between a row token i and a key token j (both indexed in one sequence):
//   allowed = (j <= i  or  (spatial and block_i >= 0 and block_i == block_j))
//             and (not query_j  or  block_i == block_j)
// i.e. causal, plus both directions inside a block when spatial attention is on, and queries seen
// only from their own block. Rows are the last Tq of the Tk keys (new tokens after a cache).
struct MaskInputs {
  torch::Tensor row_block;  // (B, Tq) int64
  torch::Tensor key_block;  // (B, Tk) int64
  torch::Tensor key_query;  // (B, Tk) bool
  bool spatial = true;
};
// The dense rule for rows [row_begin, row_end) of the Tq rows (B, rows, Tk) bool: true = allowed.
torch::Tensor attention_allowed(const MaskInputs& mask, int64_t row_begin, int64_t row_end);

// softmax(q k^T / sqrt(hd) + mask) v over query chunks of `chunk` rows: memory O(chunk x Tk) per
// head instead of O(Tq x Tk). A custom autograd Function: backward recomputes each chunk's
// probabilities from q, k, v and the saved per-row log-sum-exp (nothing of size Tq x Tk is kept
// between the passes). Keys beyond the last one any row of a chunk may see are skipped.
// q (B, H, Tq, hd), k and v (B, H, Tk, hd) (GQA heads already repeated) -> (B, H, Tq, hd).
// Scores and softmax run in float32 whatever the input dtype; the output has q's dtype.
torch::Tensor chunked_attention(const torch::Tensor& q, const torch::Tensor& k,
                                const torch::Tensor& v, const MaskInputs& mask, int64_t chunk);
// The same, materialising the whole (B, H, Tq, Tk) score matrix: the reference for tests.
torch::Tensor naive_attention(const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v, const MaskInputs& mask);

// RoPE in the half-split ("rotate_half") form of Hugging Face LLaMA weights:
// x' = x * cos + rotate_half(x) * sin, rotate_half(x) = (-x2, x1) of the two halves, angles
// position * theta^(-2i / hd) with the inverse frequencies rescaled by the config's rope_scaling.
torch::Tensor rope_inverse_frequencies(const WorldModelConfig& config);  // (hd / 2) float32
struct RopeTables {
  torch::Tensor cos, sin;  // (B, 1, T, hd) in the activations' dtype
};
// Angles in float32 (as Hugging Face computes them), cast to `dtype`.
RopeTables rope_tables(const torch::Tensor& positions, const torch::Tensor& inv_freq,
                       torch::ScalarType dtype);
torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& rope);  // x (B, H, T, hd)

// K and V of every token fed so far, per layer, in buffers that grow by doubling (appending one
// token does not copy the cache), plus the tokens' blocks and query flags for the mask.
struct KVCache {
  std::vector<torch::Tensor> k, v;  // per layer (B, Hkv, capacity, hd); first length() valid
  torch::Tensor block, query;       // (B, capacity) int64 / bool
  int64_t length = 0;

  // Appends layer `layer`'s new keys and values (B, Hkv, T, hd); returns all valid (B, Hkv, P + T,
  // hd).
  std::pair<torch::Tensor, torch::Tensor> append(size_t layer, const torch::Tensor& k_new,
                                                 const torch::Tensor& v_new);
  // Appends the new tokens' layout (after every layer appended; moves length forward).
  void commit(const AttentionLayout& layout);
  void truncate(int64_t n);
  KVCache clone() const;
};

// RMSNorm, computed in float32 whatever the input dtype (FACTS.md 8), returned in the input's
// dtype.
struct RMSNormImpl : torch::nn::Module {
  RMSNormImpl(int64_t dim, double eps, const torch::TensorOptions& options = {});
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight;  // (d)
  double eps;
};
TORCH_MODULE(RMSNorm);

// LoRA adapter (FACTS.md 8): h += (alpha / r) B A x; A (r, in) random, B (out, r) zero at start.
struct LoraAdapterImpl : torch::nn::Module {
  LoraAdapterImpl(int64_t in, int64_t out, int rank, float alpha);
  torch::Tensor forward(const torch::Tensor& x);  // the update only
  torch::Tensor a, b;
  float scale;
};
TORCH_MODULE(LoraAdapter);

// A bias-free linear layer, weight (out, in) as Hugging Face stores it, that can carry a LoRA
// adapter (registered as submodule "lora", so its parameters are "<name>.lora.a" / ".lora.b").
struct LlamaLinearImpl : torch::nn::Module {
  LlamaLinearImpl(int64_t in, int64_t out, const torch::TensorOptions& options = {});
  torch::Tensor forward(const torch::Tensor& x);
  void add_lora(int rank, float alpha);  // A ~ U(+-1/sqrt(in)) like nn.Linear, B = 0; float32
  void merge_lora();                     // W += scale B A, then drops the adapter
  void drop_lora();                      // drops the adapter unmerged
  torch::Tensor weight;
  LoraAdapter lora{nullptr};
};
TORCH_MODULE(LlamaLinear);

// What every layer of one forward pass shares.
struct LayerInputs {
  RopeTables rope;
  MaskInputs mask;           // rows: the T new tokens; keys: the cached ones and the new ones
  KVCache* cache = nullptr;  // null: no cache (training, one-shot forward)
  int64_t chunk = 256;       // query rows per attention chunk
};

struct LlamaAttentionImpl : torch::nn::Module {
  LlamaAttentionImpl(const WorldModelConfig& config, const torch::TensorOptions& options);
  // x (B, T, d) -> (B, T, d); with a cache, appends this layer's keys and values to it.
  torch::Tensor forward(const torch::Tensor& x, const LayerInputs& in, size_t layer_index);
  int64_t heads, kv_heads, head_dim;
  LlamaLinear q_proj{nullptr}, k_proj{nullptr}, v_proj{nullptr}, o_proj{nullptr};
};
TORCH_MODULE(LlamaAttention);

// SwiGLU: down(silu(gate(x)) * up(x)).
struct LlamaMlpImpl : torch::nn::Module {
  LlamaMlpImpl(const WorldModelConfig& config, const torch::TensorOptions& options);
  torch::Tensor forward(const torch::Tensor& x);
  LlamaLinear gate_proj{nullptr}, up_proj{nullptr}, down_proj{nullptr};
};
TORCH_MODULE(LlamaMlp);

struct LlamaDecoderLayerImpl : torch::nn::Module {
  LlamaDecoderLayerImpl(const WorldModelConfig& config, const torch::TensorOptions& options);
  torch::Tensor forward(const torch::Tensor& x, const LayerInputs& in, size_t layer_index);
  RMSNorm input_layernorm{nullptr}, post_attention_layernorm{nullptr};
  LlamaAttention self_attn{nullptr};
  LlamaMlp mlp{nullptr};
};
TORCH_MODULE(LlamaDecoderLayer);

// The token embedding, weight (V, d); our own so that it is created in the checkpoint's dtype
// (nn::Embedding allocates a float32 table first).
struct LlamaEmbeddingImpl : torch::nn::Module {
  LlamaEmbeddingImpl(int64_t vocab, int64_t dim, const torch::TensorOptions& options);
  torch::Tensor forward(const torch::Tensor& ids);  // (B, T) int64 -> (B, T, d)
  torch::Tensor weight;
};
TORCH_MODULE(LlamaEmbedding);

// "model": embed_tokens, layers, norm.
struct LlamaBodyImpl : torch::nn::Module {
  LlamaBodyImpl(const WorldModelConfig& config, const torch::TensorOptions& options);
  LlamaEmbedding embed_tokens{nullptr};
  torch::nn::ModuleList layers{nullptr};
  RMSNorm norm{nullptr};
};
TORCH_MODULE(LlamaBody);

struct LlamaNetImpl : torch::nn::Module {
  // Parameters are created with `options` (dtype, device) and, when `initialise_weights`,
  // drawn by initialise(seed); a loader that overwrites every tensor passes false and never
  // touches the memory twice.
  explicit LlamaNetImpl(const WorldModelConfig& config, const torch::TensorOptions& options = {},
                        bool initialise_weights = true, uint64_t seed = 0);
  // ids (B, T) int64 -> hidden states after the final norm (B, T, d). `cache` (optional) holds
  // the tokens before these and receives them (inference only: the cache is written in place,
  // outside autograd). Spatial attention and the chunk size come from the config.
  torch::Tensor forward_hidden(const torch::Tensor& ids, const AttentionLayout& layout,
                               KVCache* cache = nullptr);
  // hidden (..., d) -> logits (..., V) float32 (for the loss, pick the rows first: V is large).
  torch::Tensor logits(const torch::Tensor& hidden);
  torch::Tensor forward(const torch::Tensor& ids, const AttentionLayout& layout,
                        KVCache* cache = nullptr) {
    return logits(forward_hidden(ids, layout, cache));
  }
  KVCache empty_cache() const;
  int64_t parameter_count();
  // N(0, init_std) for linear and embedding weights, ones for the norms (a fresh network).
  void initialise(uint64_t seed);
  // Every LlamaLinear of the decoder layers by its Hugging Face short name ("q_proj", "k_proj",
  // "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj"), e.g. to attach LoRA adapters.
  std::vector<std::pair<std::string, LlamaLinear>> linears(
      const std::vector<std::string>& short_names);

  WorldModelConfig config;
  LlamaBody model{nullptr};
  LlamaLinear lm_head{nullptr};  // shares model.embed_tokens.weight when config.tie_embeddings
  torch::Tensor inv_freq;        // (hd / 2) float32, derived from the config: not saved state
};
TORCH_MODULE(LlamaNet);

// Weight files of the world model: the parameters by their Hugging Face names (LoRA adapters
// excluded) plus __metadata__ {format, format_version, config (JSON), and `extra`}.
constexpr const char* kWorldModelFormat = "occllama-world-model";
constexpr int kWorldModelFormatVersion = 1;
SafeTensors world_model_weights(LlamaNet& net, DType float_dtype,
                                const std::map<std::string, std::string>& extra);
// Checks format and version, builds the network from the stored config and loads it strictly;
// errors name `where` and the tensor.
// The config stored in a world-model weight file's __metadata__, after checking its format name
// and version; errors name `where`.
WorldModelConfig world_model_config_from_metadata(
    const std::map<std::string, std::string>& metadata, const std::string& where);
LlamaNet load_world_model_weights(const SafeTensors& st, const std::string& where);
// The network behind a WorldModel, e.g. to run validation generation on the network being
// trained: wrap shares the parameters (no copy) and requires `options` to name the network's
// own device and dtype. Generation switches nothing back: call net->train() after if needed.
struct WorldModelAccess {
  static WorldModel wrap(LlamaNet net, const ModelOptions& options);
  static LlamaNet net(const WorldModel& model);
};

// torch dtype / device from the option strings; errors name the option.
torch::Device parse_device(const std::string& device);
torch::ScalarType parse_dtype_option(const std::string& dtype);

}  // namespace occ::model
