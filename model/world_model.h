// The generative world model for inference: a LLaMA decoder over the unified vocabulary with
// spatial attention inside scenes and learnable scene queries that predict a whole scene in one
// forward pass (the paper's Algorithm 1). Plain C++ types only (torch stays inside model/);
// training goes through model/internal/llama_net.h. docs/MODEL.md "World model" describes the
// sequence layout, the attention rule and where the queries sit in a training sequence.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "model/world_model_config.h"

namespace occ::model {

// A token sequence with what attention needs to know about each token. Tokens come in blocks:
// a causal token is a block of its own; a scene is one block (its tokens see each other
// bidirectionally when spatial attention is on); a query block holds the <que_i> tokens that
// predict the scene after them and is seen by nothing outside itself. Rotary positions count
// the visible tokens: a query block takes the positions of the scene it predicts, so that the
// scene that replaces it (at inference) or follows it (in training) sits at the same positions.
struct TokenSequence {
  std::vector<int32_t> ids;        // vocabulary ids
  std::vector<int32_t> positions;  // rotary position of each token
  std::vector<int32_t> block;      // -1: causal token; >= 0: the id of its scene or query block
  std::vector<uint8_t> query;      // 1: a scene query (hidden from every other block)
  int32_t next_position = 0;       // position of the next visible token
  int32_t next_block = 0;          // id of the next block

  size_t size() const { return ids.size(); }
  void append(int32_t id);                             // one causal token
  void append(const std::vector<int32_t>& ids);        // causal tokens (text, actions, markers)
  void append_scene(const std::vector<int32_t>& ids);  // one scene block (vocabulary ids)
  // A query block of `count` tokens with ids first_query_id + i at the positions the next
  // `count` visible tokens will take (the position counter does not move).
  void append_queries(int32_t first_query_id, int count);
  // Consistent lengths, ids in [0, vocab_size), blocks contiguous, positions below
  // max_positions; occ::Error(where, ...) otherwise.
  void validate(const WorldModelConfig& config, const std::string& where) const;
};

// Row-major (rows, cols) float32, e.g. logits (T, V).
struct Matrix {
  int64_t rows = 0, cols = 0;
  std::vector<float> values;
  const float* row(int64_t r) const { return values.data() + r * cols; }
};

struct ModelOptions {
  std::string device = "cpu";     // "cpu", "cuda", "cuda:1"
  std::string dtype = "float32";  // weights and matmuls: "float32" or "bfloat16"; RMSNorm,
                                  // softmax and logits stay float32
};

// Token choice from logits. temperature 0 is greedy (argmax, ties to the lowest id); otherwise
// softmax(logits / temperature) restricted to the top_k largest (0 = all) and then to the
// smallest set whose probability reaches top_p (1 = all), drawn with the sampler's own generator.
struct SamplingOptions {
  float temperature = 0.0f;
  int top_k = 0;
  float top_p = 1.0f;
  uint64_t seed = 0;
};

class Sampler {
 public:
  explicit Sampler(const SamplingOptions& options = {});  // invalid options -> occ::Error
  // Picks an index in [begin, end) of `logits` (the ids outside are never chosen).
  int32_t pick(const float* logits, int32_t begin, int32_t end);
  const SamplingOptions& options() const { return options_; }

 private:
  SamplingOptions options_;
  std::mt19937_64 rng_;
  std::vector<std::pair<float, int32_t>> scratch_;
};

enum class SceneGeneration {
  Queries,  // Algorithm 1: S queries, one forward pass, then the chosen codes fill the cache
  Tokens,   // next-token prediction, one scene token per forward pass (the slow baseline)
};

class WorldModel;

// A growing sequence with its KV cache: the prompt is fed once and every later step costs only
// the new tokens. Not thread-safe; several generations of one model may run one after another.
class Generation {
 public:
  ~Generation();
  Generation(Generation&&) noexcept;
  Generation& operator=(Generation&&) noexcept;

  const TokenSequence& sequence() const;
  // Logits (V) after the last token fed (empty before any token).
  const std::vector<float>& last_logits() const;

  // Feeds causal tokens (text, actions, <occ>, </occ>, ...).
  void feed(const std::vector<int32_t>& ids);
  // Feeds a known scene as one block: codes in [0, scene_codes), tokens_per_scene of them.
  void feed_scene(const std::vector<int32_t>& codes);
  // Predicts the next scene (the caller has fed <occ>) and appends it as a block; returns its
  // codes. Queries: one pass over S query tokens, each picks its code from the scene-code range,
  // then the codes are fed as the scene block. Tokens: S single-token steps (each code from the
  // previous position's logits); with spatial attention the finished block is fed again as a
  // block, so the cache afterwards is the same as for Queries.
  std::vector<int32_t> predict_scene(SceneGeneration mode, Sampler& sampler);
  // Generates causal tokens until one of `stop_ids` (included in the result) or max_tokens;
  // tokens are picked from [begin, end) (end 0 = the whole vocabulary).
  std::vector<int32_t> generate(int max_tokens, const std::vector<int32_t>& stop_ids,
                                Sampler& sampler, int32_t begin = 0, int32_t end = 0);
  // Drops everything after the first `length` tokens (e.g. to ask several questions about one
  // fed scene history); `length` must not cut a block.
  void truncate(size_t length);
  Generation clone() const;  // an independent copy (cache included)

  struct Impl;  // opaque (model/world_model.cpp)

 private:
  friend class WorldModel;
  explicit Generation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class WorldModel {
 public:
  // A freshly initialised network (N(0, init_std) linear and embedding weights, unit norms).
  static WorldModel create(const WorldModelConfig& config, const ModelOptions& options = {},
                           uint64_t seed = 0);
  // Weights written by save() (or by the trainer): safetensors with Hugging Face tensor names and
  // the config in __metadata__. Errors name the file.
  static WorldModel load(const std::filesystem::path& weights, const ModelOptions& options = {});
  // A Hugging Face LLaMA directory: config.json plus model.safetensors or a sharded
  // model.safetensors.index.json; bf16, fp16 or fp32 tensors, memory-mapped and copied one tensor
  // at a time. `target` (optional) is the world-model config to build: its decoder must match the
  // checkpoint's config.json, and its vocab_size may exceed the checkpoint's; the extra rows
  // (scene codes, queries, actions, markers) are initialised as docs/MODEL.md says. Without
  // `target`, the config comes from config.json (a plain causal LLaMA).
  static WorldModel load_hf(const std::filesystem::path& dir, const ModelOptions& options = {},
                            const WorldModelConfig* target = nullptr, uint64_t seed = 0);
  ~WorldModel();
  WorldModel(WorldModel&&) noexcept;
  WorldModel& operator=(WorldModel&&) noexcept;

  const WorldModelConfig& config() const;
  const std::map<std::string, std::string>& metadata() const;  // the weight file's __metadata__
  int64_t parameter_count() const;
  // Switches spatial attention (e.g. to run the ablation on the same weights).
  void set_spatial_attention(bool on);

  // Writes the weights (fp32 or bf16 on disk: "float32", "bfloat16") with the config and `extra`
  // in __metadata__, atomically.
  void save(const std::filesystem::path& path, const std::map<std::string, std::string>& extra = {},
            const std::string& dtype = "float32") const;

  // Logits (T, V) of every token of `sequence`, in one pass without a cache.
  Matrix forward_logits(const TokenSequence& sequence) const;
  // Algorithm 1 in one call: `context` ends with <occ>; appends a query block and returns the
  // logits (S, V) at the queries (row i scores scene token i).
  Matrix scene_query_logits(const TokenSequence& context) const;

  // Starts a generation from `prompt` (fed in one pass; may be empty).
  Generation start(const TokenSequence& prompt = {}) const;

  struct Impl;  // opaque (model/world_model.cpp)

 private:
  friend class Generation;
  friend struct WorldModelAccess;  // model/internal/llama_net.h: wraps a training network
  explicit WorldModel(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

}  // namespace occ::model
