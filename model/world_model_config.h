// The generative world model's hyper-parameters (a LLaMA decoder plus the scene layout), read from
// a JSON file (model/configs/wm-<name>.json) or from a Hugging Face config.json. Plain C++, no
// torch, so the CLI and the sequence builders can inspect a config without loading libtorch.
#pragma once

#include <filesystem>
#include <string>

namespace occ::model {

// RoPE frequency scaling. "llama3" (LLaMA-3.1) rescales the inverse frequencies by wavelength:
// wavelengths below original_max_positions / high_freq_factor stay, those above
// original_max_positions / low_freq_factor are divided by `factor`, and the band between is
// interpolated smoothly (the Hugging Face `rope_type: llama3` rule).
struct RopeScaling {
  std::string type = "none";  // "none" or "llama3"
  float factor = 8.0f;
  float low_freq_factor = 1.0f;
  float high_freq_factor = 4.0f;
  int original_max_positions = 8192;
};

// Where the world model's own tokens sit in the unified vocabulary (language/vocabulary.h builds
// the layout; the model only needs these ids). -1 (or 0 counts) where a vocabulary has none.
struct VocabLayout {
  int text_tokens = 0;  // ids [0, text_tokens): the language model's rows (a base LLM's vocabulary)
  int scene_begin = -1;   // scene code k (0 <= k < scene_codes) is id scene_begin + k
  int scene_codes = 0;    // K, the tokenizer's codebook size
  int query_begin = -1;   // scene query <que_i> is id query_begin + i, i < tokens per scene
  int action_begin = -1;  // action bin b is id action_begin + b
  int action_bins = 0;
  int occ_begin = -1, occ_end = -1;  // <occ>, </occ>
  int act_begin = -1, act_end = -1;  // <act>, </act>
  int bos = -1, eos = -1;            // begin of a sequence, end of a generated answer
};

struct WorldModelConfig {
  std::string name = "wm-default";

  // The decoder (a LLaMA; FACTS.md section 8). head_dim 0 means dim / heads.
  int vocab_size = 0;  // rows of the embedding and of the output head
  int dim = 256;
  int layers = 4;
  int heads = 4;
  int kv_heads = 4;  // grouped-query attention: heads % kv_heads == 0
  int head_dim = 0;
  int ffn_dim = 768;  // SwiGLU hidden width
  float norm_eps = 1e-5f;
  float rope_theta = 10000.0f;
  RopeScaling rope_scaling;
  int max_positions = 16384;    // the largest rotary position a sequence may use
  bool tie_embeddings = false;  // output head shares the embedding matrix
  float init_std = 0.02f;       // N(0, init_std) for a freshly initialised network

  // Scenes: a scene is scene_tokens_x * scene_tokens_y tokens in row-major order.
  int scene_tokens_x = 25, scene_tokens_y = 25;
  VocabLayout vocab;

  // Attention. spatial_attention: the tokens of one scene see each other bidirectionally (false:
  // plain causal, the paper's ablation). attention_chunk: query rows per block of the chunked
  // attention, which bounds its memory to chunk x sequence scores per head.
  bool spatial_attention = true;
  int attention_chunk = 256;

  int tokens_per_scene() const { return scene_tokens_x * scene_tokens_y; }
  int resolved_head_dim() const { return head_dim > 0 ? head_dim : dim / heads; }

  // Throws occ::Error(where, ...) naming the offending key (impossible sizes, ids outside the
  // vocabulary, overlapping id ranges).
  void validate(const std::string& where) const;
  std::string to_json() const;  // every key, pretty-printed
  // Unknown keys and wrong types are errors; missing keys keep the defaults above.
  static WorldModelConfig from_json(const std::string& text, const std::string& where);

  // Empty when both configs build the same decoder (vocab_size and the layers' shapes, RoPE),
  // else the first key that differs, e.g. "kv_heads".
  std::string decoder_difference(const WorldModelConfig& other) const;
};

// `name_or_path`: a JSON file, or a shipped config: "wm-default", "wm-paper-qa", "wm-paper" (the
// "wm-" may be left out).
WorldModelConfig load_world_model_config(const std::string& name_or_path);
// The file load_world_model_config reads (for messages); throws like it when there is none.
std::filesystem::path world_model_config_file(const std::string& name_or_path);

// The decoder of a Hugging Face LLaMA config.json (hidden_size, num_hidden_layers,
// num_attention_heads, num_key_value_heads, head_dim, intermediate_size, rms_norm_eps, rope_theta,
// rope_scaling, max_position_embeddings, vocab_size, tie_word_embeddings). The vocabulary layout
// is text only (vocab.text_tokens = vocab_size). Errors name the file and the key.
WorldModelConfig world_model_config_from_hf(const std::filesystem::path& config_json);
// The same from the file's text; `where` names it in errors, `name` becomes the config's name.
WorldModelConfig world_model_config_from_hf_text(const std::string& text, const std::string& where,
                                                 const std::string& name);

}  // namespace occ::model
