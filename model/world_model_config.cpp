#include "model/world_model_config.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/tokenizer_config.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"

namespace occ::model {
namespace {

using json = nlohmann::json;

// One table of keys per struct drives parsing, printing and the unknown-key check, so they cannot
// drift apart.
template <typename S>
struct Field {
  std::function<void(const json&, S&, const std::string&)> read;
  std::function<json(const S&)> write;
};
template <typename S>
using Table = std::vector<std::pair<std::string, Field<S>>>;

// nlohmann's get<int>() converts a float such as 1e20 with undefined behaviour: integers are
// checked for type and range first (a json::type_error, so that read_object names the key).
int int_value(const json& j) {
  if (!j.is_number_integer() || j.get<int64_t>() < INT32_MIN || j.get<int64_t>() > INT32_MAX)
    throw json::type_error::create(302, "expected an integer in int range, found " + j.dump(), &j);
  return int(j.get<int64_t>());
}

template <typename T>
T value_of(const json& j) {
  if constexpr (std::is_same_v<T, int>)
    return int_value(j);
  else
    return j.get<T>();
}

template <typename S, typename T>
Field<S> field(T S::*member) {
  return Field<S>{[member](const json& j, S& s, const std::string&) { s.*member = value_of<T>(j); },
                  [member](const S& s) { return json(s.*member); }};
}

template <typename S>
void read_object(const json& j, const Table<S>& table, S& out, const std::string& where,
                 const std::string& prefix) {
  if (!j.is_object())
    throw Error(where, (prefix.empty() ? "a world-model config" : "key \"" + prefix + "\"") +
                           " must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    auto f = std::find_if(table.begin(), table.end(),
                          [&](const auto& e) { return e.first == it.key(); });
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (f == table.end()) {
      std::string known;
      for (const auto& e : table) known += (known.empty() ? "" : ", ") + e.first;
      throw Error(where, "unknown key \"" + key + "\" (known keys" +
                             (prefix.empty() ? "" : " of " + prefix) + ": " + known + ")");
    }
    try {
      f->second.read(it.value(), out, key);
    } catch (const json::exception& e) {
      throw Error(where, "key \"" + key + "\" has the wrong type: " + e.what());
    }
  }
}

template <typename S>
json write_object(const Table<S>& table, const S& s) {
  json j = json::object();
  for (const auto& [key, f] : table) j[key] = f.write(s);
  return j;
}

const Table<RopeScaling>& rope_fields() {
  static const Table<RopeScaling> t = {
      {"type", field(&RopeScaling::type)},
      {"factor", field(&RopeScaling::factor)},
      {"low_freq_factor", field(&RopeScaling::low_freq_factor)},
      {"high_freq_factor", field(&RopeScaling::high_freq_factor)},
      {"original_max_positions", field(&RopeScaling::original_max_positions)},
  };
  return t;
}

const Table<VocabLayout>& vocab_fields() {
  static const Table<VocabLayout> t = {
      {"text_tokens", field(&VocabLayout::text_tokens)},
      {"scene_begin", field(&VocabLayout::scene_begin)},
      {"scene_codes", field(&VocabLayout::scene_codes)},
      {"query_begin", field(&VocabLayout::query_begin)},
      {"action_begin", field(&VocabLayout::action_begin)},
      {"action_bins", field(&VocabLayout::action_bins)},
      {"occ_begin", field(&VocabLayout::occ_begin)},
      {"occ_end", field(&VocabLayout::occ_end)},
      {"act_begin", field(&VocabLayout::act_begin)},
      {"act_end", field(&VocabLayout::act_end)},
      {"bos", field(&VocabLayout::bos)},
      {"eos", field(&VocabLayout::eos)},
  };
  return t;
}

template <typename S, typename Sub>
Field<S> nested(Sub S::*member, const Table<Sub>& (*table)()) {
  return Field<S>{[member, table](const json& j, S& s, const std::string& key) {
                    // The error location is filled in by read_object's caller (where).
                    read_object(j, table(), s.*member, "", key);
                  },
                  [member, table](const S& s) { return write_object(table(), s.*member); }};
}

const Table<WorldModelConfig>& config_fields() {
  static const Table<WorldModelConfig> t = {
      {"name", field(&WorldModelConfig::name)},
      {"vocab_size", field(&WorldModelConfig::vocab_size)},
      {"dim", field(&WorldModelConfig::dim)},
      {"layers", field(&WorldModelConfig::layers)},
      {"heads", field(&WorldModelConfig::heads)},
      {"kv_heads", field(&WorldModelConfig::kv_heads)},
      {"head_dim", field(&WorldModelConfig::head_dim)},
      {"ffn_dim", field(&WorldModelConfig::ffn_dim)},
      {"norm_eps", field(&WorldModelConfig::norm_eps)},
      {"rope_theta", field(&WorldModelConfig::rope_theta)},
      {"rope_scaling", nested(&WorldModelConfig::rope_scaling, &rope_fields)},
      {"max_positions", field(&WorldModelConfig::max_positions)},
      {"tie_embeddings", field(&WorldModelConfig::tie_embeddings)},
      {"init_std", field(&WorldModelConfig::init_std)},
      {"scene_tokens_x", field(&WorldModelConfig::scene_tokens_x)},
      {"scene_tokens_y", field(&WorldModelConfig::scene_tokens_y)},
      {"vocab", nested(&WorldModelConfig::vocab, &vocab_fields)},
      {"spatial_attention", field(&WorldModelConfig::spatial_attention)},
      {"attention_chunk", field(&WorldModelConfig::attention_chunk)},
  };
  return t;
}

void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw Error(where, what);
}

// Keys that shape the decoder's tensors or its numerics (checked against a checkpoint).
const char* const kDecoderKeys[] = {"vocab_size", "dim",          "layers",        "heads",
                                    "kv_heads",   "head_dim",     "ffn_dim",       "norm_eps",
                                    "rope_theta", "rope_scaling", "tie_embeddings"};

}  // namespace

void WorldModelConfig::validate(const std::string& where) const {
  auto positive = [&](long long v, const char* key) {
    require(v > 0, where, std::string(key) + " must be positive, got " + std::to_string(v));
  };
  positive(vocab_size, "vocab_size");
  positive(dim, "dim");
  positive(layers, "layers");
  positive(heads, "heads");
  positive(kv_heads, "kv_heads");
  positive(ffn_dim, "ffn_dim");
  positive(max_positions, "max_positions");
  positive(scene_tokens_x, "scene_tokens_x");
  positive(scene_tokens_y, "scene_tokens_y");
  positive(attention_chunk, "attention_chunk");
  // tokens_per_scene() multiplies these as ints: bounded so that it cannot overflow.
  require(scene_tokens_x <= 4096 && scene_tokens_y <= 4096, where,
          "scene_tokens_x and scene_tokens_y are over the limit of 4096");
  require(head_dim >= 0, where, "head_dim must be >= 0 (0: dim / heads)");
  require(head_dim > 0 || dim % heads == 0, where,
          "dim " + std::to_string(dim) + " is not divisible by heads " + std::to_string(heads) +
              " (or set head_dim)");
  require(resolved_head_dim() % 2 == 0, where,
          "the head width " + std::to_string(resolved_head_dim()) + " must be even (rotary pairs)");
  require(heads % kv_heads == 0, where,
          "heads " + std::to_string(heads) + " is not a multiple of kv_heads " +
              std::to_string(kv_heads));
  require(std::isfinite(norm_eps) && norm_eps > 0, where, "norm_eps must be a positive number");
  require(std::isfinite(rope_theta) && rope_theta > 1, where, "rope_theta must be a number > 1");
  require(std::isfinite(init_std) && init_std > 0, where, "init_std must be a positive number");
  const RopeScaling& rs = rope_scaling;
  require(rs.type == "none" || rs.type == "llama3", where,
          "rope_scaling.type must be \"none\" or \"llama3\", got \"" + rs.type + "\"");
  if (rs.type == "llama3") {
    require(rs.factor >= 1 && std::isfinite(rs.factor), where, "rope_scaling.factor must be >= 1");
    require(rs.low_freq_factor > 0 && rs.high_freq_factor > rs.low_freq_factor, where,
            "rope_scaling needs 0 < low_freq_factor < high_freq_factor");
    require(rs.original_max_positions > 0, where,
            "rope_scaling.original_max_positions must be positive");
  }

  // The vocabulary layout: every range inside [0, vocab_size) and no two overlapping.
  const VocabLayout& v = vocab;
  require(v.text_tokens >= 0 && v.text_tokens <= vocab_size, where,
          "vocab.text_tokens " + std::to_string(v.text_tokens) +
              " must lie in [0, vocab_size = " + std::to_string(vocab_size) + "]");
  struct Range {
    std::string name;
    long long begin, count;
  };
  std::vector<Range> ranges{{"vocab.text_tokens", 0, v.text_tokens}};
  auto add_range = [&](const std::string& name, int begin, long long count, const char* count_key) {
    require(count >= 0, where, std::string(count_key) + " must be >= 0");
    if (begin < 0) {
      require(count == 0 || std::string(count_key) == "tokens per scene", where,
              name + " is -1 but " + count_key + " is " + std::to_string(count));
      return;
    }
    require(begin + count <= vocab_size, where,
            name + " [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
                ") lies outside the vocabulary of " + std::to_string(vocab_size) + " ids");
    ranges.push_back({name, begin, count});
  };
  add_range("vocab.scene_begin", v.scene_begin, v.scene_codes, "vocab.scene_codes");
  add_range("vocab.query_begin", v.query_begin, v.query_begin < 0 ? 0 : tokens_per_scene(),
            "tokens per scene");
  add_range("vocab.action_begin", v.action_begin, v.action_bins, "vocab.action_bins");
  const std::pair<const char*, int> singles[] = {{"vocab.occ_begin", v.occ_begin},
                                                 {"vocab.occ_end", v.occ_end},
                                                 {"vocab.act_begin", v.act_begin},
                                                 {"vocab.act_end", v.act_end},
                                                 {"vocab.bos", v.bos},
                                                 {"vocab.eos", v.eos}};
  for (const auto& [name, id] : singles) {
    require(id >= -1, where, std::string(name) + " must be -1 (none) or an id");
    // bos and eos may be text tokens of a base LLM (LLaMA's own <s>, </s>, <|eot_id|>).
    const bool may_be_text = std::string(name) == "vocab.bos" || std::string(name) == "vocab.eos";
    if (id >= 0 && may_be_text && id < v.text_tokens) continue;
    add_range(name, id, id < 0 ? 0 : 1, "1");
  }
  std::sort(ranges.begin(), ranges.end(),
            [](const Range& a, const Range& b) { return a.begin < b.begin; });
  for (size_t i = 1; i < ranges.size(); ++i) {
    const Range &a = ranges[i - 1], &b = ranges[i];
    require(b.count == 0 || a.count == 0 || b.begin >= a.begin + a.count, where,
            b.name + " (id " + std::to_string(b.begin) + ") overlaps " + a.name + " [" +
                std::to_string(a.begin) + ", " + std::to_string(a.begin + a.count) + ")");
  }
}

std::string WorldModelConfig::to_json() const {
  return write_object(config_fields(), *this).dump(2);
}

WorldModelConfig WorldModelConfig::from_json(const std::string& text, const std::string& where) {
  check_json_limits(text, where);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
  WorldModelConfig config;
  try {
    read_object(j, config_fields(), config, where, "");
  } catch (const Error& e) {
    if (!e.where().empty()) throw;
    throw Error(where, e.problem());  // from a nested object: name the file
  }
  config.validate(where);
  return config;
}

std::string WorldModelConfig::decoder_difference(const WorldModelConfig& other) const {
  const json mine = json::parse(to_json()), theirs = json::parse(other.to_json());
  for (const char* key : kDecoderKeys) {
    if (std::string(key) == "head_dim") {
      if (resolved_head_dim() != other.resolved_head_dim()) return key;
      continue;
    }
    if (std::string(key) == "rope_scaling") {
      // Only the type matters when it is "none".
      if (rope_scaling.type != other.rope_scaling.type) return "rope_scaling.type";
      if (rope_scaling.type != "none" && mine[key] != theirs[key]) return key;
      continue;
    }
    if (mine[key] != theirs[key]) return key;
  }
  return {};
}

std::filesystem::path world_model_config_file(const std::string& name_or_path) {
  std::filesystem::path path(name_or_path);
  if (!std::filesystem::exists(path) && path.extension().empty()) {
    const std::filesystem::path dir = model_data_dir() / "configs";
    const std::string stem =
        name_or_path.rfind("wm-", 0) == 0 ? name_or_path : "wm-" + name_or_path;
    const std::filesystem::path shipped = dir / (stem + ".json");
    if (!std::filesystem::exists(shipped))
      throw Error(name_or_path, "no such config file, and no shipped world-model config " + stem +
                                    ".json in " + dir.string());
    path = shipped;
  }
  return path;
}

WorldModelConfig load_world_model_config(const std::string& name_or_path) {
  const std::filesystem::path path = world_model_config_file(name_or_path);
  return WorldModelConfig::from_json(read_json_file(path), path.string());
}

WorldModelConfig world_model_config_from_hf(const std::filesystem::path& config_json) {
  return world_model_config_from_hf_text(read_json_file(config_json), config_json.string(),
                                         "hf-" + config_json.parent_path().filename().string());
}

WorldModelConfig world_model_config_from_hf_text(const std::string& text, const std::string& where,
                                                 const std::string& name) {
  check_json_limits(text, where);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
  require(j.is_object(), where, "a Hugging Face config.json must be a JSON object");
  if (j.contains("model_type") && j["model_type"].is_string()) {
    const std::string type = j["model_type"].get<std::string>();
    require(type == "llama", where,
            "model_type is \"" + type + "\", only \"llama\" checkpoints are supported");
  }
  auto get_int = [&](const char* key, bool required, int fallback) -> int {
    if (!j.contains(key) || j[key].is_null()) {
      require(!required, where, std::string("missing key \"") + key + "\"");
      return fallback;
    }
    require(j[key].is_number_integer() && j[key].get<int64_t>() >= INT32_MIN &&
                j[key].get<int64_t>() <= INT32_MAX,
            where, std::string("key \"") + key + "\" must be an integer");
    return int(j[key].get<int64_t>());
  };
  auto get_float = [&](const json& obj, const char* key, float fallback) -> float {
    if (!obj.contains(key) || obj[key].is_null()) return fallback;
    require(obj[key].is_number(), where, std::string("key \"") + key + "\" must be a number");
    return obj[key].get<float>();
  };
  WorldModelConfig c;
  c.name = name;
  c.dim = get_int("hidden_size", true, 0);
  c.layers = get_int("num_hidden_layers", true, 0);
  c.heads = get_int("num_attention_heads", true, 0);
  c.kv_heads = get_int("num_key_value_heads", false, c.heads);
  c.ffn_dim = get_int("intermediate_size", true, 0);
  c.vocab_size = get_int("vocab_size", true, 0);
  c.max_positions = get_int("max_position_embeddings", false, 4096);
  c.head_dim = get_int("head_dim", false, 0);
  if (c.heads > 0 && c.head_dim * c.heads == c.dim) c.head_dim = 0;  // the default, kept implicit
  c.norm_eps = get_float(j, "rms_norm_eps", 1e-6f);
  c.rope_theta = get_float(j, "rope_theta", 10000.0f);
  if (j.contains("tie_word_embeddings")) {
    require(j["tie_word_embeddings"].is_boolean(), where,
            "key \"tie_word_embeddings\" must be true or false");
    c.tie_embeddings = j["tie_word_embeddings"].get<bool>();
  }
  for (const char* key : {"attention_bias", "mlp_bias"})
    if (j.contains(key) && j[key].is_boolean())
      require(!j[key].get<bool>(), where,
              std::string(key) + " is true: LLaMA layers with biases are not supported");
  if (j.contains("rope_scaling") && !j["rope_scaling"].is_null()) {
    const json& rs = j["rope_scaling"];
    require(rs.is_object(), where, "rope_scaling must be an object or null");
    std::string type;
    for (const char* key : {"rope_type", "type"})
      if (rs.contains(key) && rs[key].is_string()) type = rs[key].get<std::string>();
    require(type == "llama3" || type == "default", where,
            "rope_scaling type \"" + type + "\" is not supported (only \"llama3\")");
    if (type == "llama3") {
      c.rope_scaling.type = "llama3";
      c.rope_scaling.factor = get_float(rs, "factor", 8.0f);
      c.rope_scaling.low_freq_factor = get_float(rs, "low_freq_factor", 1.0f);
      c.rope_scaling.high_freq_factor = get_float(rs, "high_freq_factor", 4.0f);
      // Range-checked: converting a float outside int's range is undefined behaviour.
      const float original = get_float(rs, "original_max_position_embeddings", 8192.0f);
      require(original >= 1 && original <= float(INT32_MAX / 2), where,
              "rope_scaling.original_max_position_embeddings is out of range");
      c.rope_scaling.original_max_positions = int(original);
    }
  }
  c.scene_tokens_x = c.scene_tokens_y = 1;  // no scenes: a plain causal LLaMA
  c.spatial_attention = false;
  c.vocab = VocabLayout{};
  c.vocab.text_tokens = c.vocab_size;
  for (const auto& [key, dst] :
       {std::pair{"bos_token_id", &c.vocab.bos}, std::pair{"eos_token_id", &c.vocab.eos}})
    if (j.contains(key) && j[key].is_number_integer() && j[key].get<int64_t>() >= -1 &&
        j[key].get<int64_t>() <= INT32_MAX)
      *dst = int(j[key].get<int64_t>());
  c.validate(where);
  return c;
}

}  // namespace occ::model
