#include "model/tokenizer_config.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/classes.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"

#ifndef OCC_MODEL_DIR
#error "OCC_MODEL_DIR must point at the model/ source folder"
#endif

namespace occ::model {
namespace {

using json = nlohmann::json;

// One table of keys drives parsing, printing and the unknown-key check, so they cannot drift.
struct Field {
  std::function<void(const json&, TokenizerConfig&)> read;
  std::function<json(const TokenizerConfig&)> write;
};

// nlohmann's get<int>() converts a float such as 1e20 with undefined behaviour: integers are
// checked for type and range first.
int int_value(const json& j) {
  if (!j.is_number_integer() || j.get<int64_t>() < INT32_MIN || j.get<int64_t>() > INT32_MAX)
    throw std::domain_error("expected an integer, found " + j.dump());
  return int(j.get<int64_t>());
}

template <typename T>
T value_of(const json& j) {
  if constexpr (std::is_same_v<T, int>) {
    return int_value(j);
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    if (!j.is_array()) throw std::domain_error("expected a list of integers, found " + j.dump());
    std::vector<int> out;
    for (const json& v : j) out.push_back(int_value(v));
    return out;
  } else {
    return j.get<T>();
  }
}

template <typename T>
Field field(T TokenizerConfig::*member) {
  return Field{[member](const json& j, TokenizerConfig& c) { c.*member = value_of<T>(j); },
               [member](const TokenizerConfig& c) { return json(c.*member); }};
}

const std::vector<std::pair<std::string, Field>>& fields() {
  static const std::vector<std::pair<std::string, Field>> table = {
      {"name", field(&TokenizerConfig::name)},
      {"grid_x", field(&TokenizerConfig::grid_x)},
      {"grid_y", field(&TokenizerConfig::grid_y)},
      {"grid_z", field(&TokenizerConfig::grid_z)},
      {"height_embed", field(&TokenizerConfig::height_embed)},
      {"label_embed", field(&TokenizerConfig::label_embed)},
      {"point_hidden", field(&TokenizerConfig::point_hidden)},
      {"encoder_channels", field(&TokenizerConfig::encoder_channels)},
      {"downsample", field(&TokenizerConfig::downsample)},
      {"swin_blocks", field(&TokenizerConfig::swin_blocks)},
      {"swin_heads", field(&TokenizerConfig::swin_heads)},
      {"swin_window", field(&TokenizerConfig::swin_window)},
      {"swin_mlp_ratio", field(&TokenizerConfig::swin_mlp_ratio)},
      {"latent_channels", field(&TokenizerConfig::latent_channels)},
      {"codebook_size", field(&TokenizerConfig::codebook_size)},
      {"commitment", field(&TokenizerConfig::commitment)},
      {"revive_every", field(&TokenizerConfig::revive_every)},
      {"revive_threshold", field(&TokenizerConfig::revive_threshold)},
      {"decoder_channels", field(&TokenizerConfig::decoder_channels)},
      {"voxel_channels", field(&TokenizerConfig::voxel_channels)},
      {"class_hidden", field(&TokenizerConfig::class_hidden)},
      {"w_ce_geo", field(&TokenizerConfig::w_ce_geo)},
      {"w_lovasz_geo", field(&TokenizerConfig::w_lovasz_geo)},
      {"w_ce_sem", field(&TokenizerConfig::w_ce_sem)},
      {"w_lovasz_sem", field(&TokenizerConfig::w_lovasz_sem)},
      {"w_embed", field(&TokenizerConfig::w_embed)},
      {"sem_class_weights", field(&TokenizerConfig::sem_class_weights)},
      {"geo_class_weights", field(&TokenizerConfig::geo_class_weights)},
      {"occupied_margin", field(&TokenizerConfig::occupied_margin)},
      {"class_prior_correction", field(&TokenizerConfig::class_prior_correction)},
  };
  return table;
}

void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw Error(where, what);
}

}  // namespace

int TokenizerConfig::stages() const {
  int s = 0;
  for (int r = downsample; r > 1; r /= 2) ++s;
  return s;
}

void TokenizerConfig::validate(const std::string& where) const {
  // The upper bound refuses a hostile config before the network is allocated from it.
  auto positive = [&](int v, const char* key) {
    require(v > 0, where, std::string(key) + " must be positive, got " + std::to_string(v));
    require(v <= kMaxTokenizerSize, where,
            std::string(key) + " is " + std::to_string(v) + ", over the limit of " +
                std::to_string(kMaxTokenizerSize));
  };
  positive(grid_x, "grid_x");
  positive(grid_y, "grid_y");
  positive(grid_z, "grid_z");
  positive(height_embed, "height_embed");
  positive(label_embed, "label_embed");
  positive(point_hidden, "point_hidden");
  positive(swin_heads, "swin_heads");
  positive(swin_window, "swin_window");
  positive(latent_channels, "latent_channels");
  positive(codebook_size, "codebook_size");
  positive(voxel_channels, "voxel_channels");
  positive(class_hidden, "class_hidden");
  require(swin_blocks >= 0 && swin_blocks <= kMaxTokenizerSize, where,
          "swin_blocks must be in 0.." + std::to_string(kMaxTokenizerSize));
  require(revive_every >= 0, where, "revive_every must be >= 0");
  require(downsample >= 1 && (downsample & (downsample - 1)) == 0, where,
          "downsample must be a power of two (1, 2, 4, 8, ...), got " + std::to_string(downsample));
  require(grid_x % downsample == 0 && grid_y % downsample == 0, where,
          "grid " + std::to_string(grid_x) + " x " + std::to_string(grid_y) +
              " is not divisible by downsample " + std::to_string(downsample));
  const size_t n = size_t(stages()) + 1;
  require(encoder_channels.size() == n, where,
          "encoder_channels needs log2(downsample) + 1 = " + std::to_string(n) + " entries, got " +
              std::to_string(encoder_channels.size()));
  require(downsample >= 2, where, "downsample must be at least 2 (the decoder's last up-sampling is a pixel shuffle)");
  require(decoder_channels.size() == n - 1, where,
          "decoder_channels needs log2(downsample) = " + std::to_string(n - 1) + " entries, got " +
              std::to_string(decoder_channels.size()));
  for (int c : encoder_channels) positive(c, "encoder_channels[]");
  for (int c : decoder_channels) positive(c, "decoder_channels[]");
  if (swin_blocks > 0) {
    require(latent_channels % swin_heads == 0, where,
            "latent_channels " + std::to_string(latent_channels) + " is not divisible by swin_heads " +
                std::to_string(swin_heads));
    require(tokens_x() % swin_window == 0 && tokens_y() % swin_window == 0, where,
            "token grid " + std::to_string(tokens_x()) + " x " + std::to_string(tokens_y()) +
                " is not divisible by swin_window " + std::to_string(swin_window));
    require(swin_mlp_ratio > 0 && swin_mlp_ratio <= 64, where, "swin_mlp_ratio must be in (0, 64]");
  }
  require(codebook_size <= 65536, where, "codebook_size must be <= 65536");
  require(commitment >= 0 && revive_threshold >= 0, where,
          "commitment and revive_threshold must be >= 0");
  for (float w : {w_ce_geo, w_lovasz_geo, w_ce_sem, w_lovasz_sem, w_embed})
    require(w >= 0, where, "loss weights must be >= 0");
  for (const auto& [key, weights] : {std::pair{"sem_class_weights", &sem_class_weights},
                                     std::pair{"geo_class_weights", &geo_class_weights}}) {
    require(weights->empty() || weights->size() == size_t(kNumSemanticClasses), where,
            std::string(key) + " needs " + std::to_string(kNumSemanticClasses) + " entries (one per semantic class), got " +
                std::to_string(weights->size()));
    for (float w : *weights) require(w >= 0, where, std::string(key) + " entries must be >= 0");
  }
  require(std::isfinite(occupied_margin), where, "occupied_margin must be a finite number");
  require(std::isfinite(class_prior_correction), where, "class_prior_correction must be a finite number");
  if (class_prior_correction != 0)
    for (float w : sem_class_weights)
      require(w > 0, where, "class_prior_correction needs sem_class_weights > 0 (it takes their logarithm)");
}

void TokenizerConfig::take_tunable_keys(const TokenizerConfig& other) {
  w_ce_geo = other.w_ce_geo;
  w_lovasz_geo = other.w_lovasz_geo;
  w_ce_sem = other.w_ce_sem;
  w_lovasz_sem = other.w_lovasz_sem;
  w_embed = other.w_embed;
  sem_class_weights = other.sem_class_weights;
  geo_class_weights = other.geo_class_weights;
  occupied_margin = other.occupied_margin;
  class_prior_correction = other.class_prior_correction;
}

std::string TokenizerConfig::architecture_difference(const TokenizerConfig& other) const {
  TokenizerConfig a = *this;
  a.take_tunable_keys(other);
  a.name = other.name;
  const json mine = json::parse(a.to_json()), theirs = json::parse(other.to_json());
  for (const auto& [key, f] : fields())
    if (mine[key] != theirs[key]) return key;
  return {};
}

std::string TokenizerConfig::to_json() const {
  json j = json::object();
  for (const auto& [key, f] : fields()) j[key] = f.write(*this);
  return j.dump(2);
}

TokenizerConfig TokenizerConfig::from_json(const std::string& text, const std::string& where) {
  check_json_limits(text, where);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
  require(j.is_object(), where, "a tokenizer config must be a JSON object");
  TokenizerConfig config;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto& table = fields();
    auto f = std::find_if(table.begin(), table.end(),
                          [&](const auto& entry) { return entry.first == it.key(); });
    if (f == table.end()) {
      std::string known;
      for (const auto& entry : table) known += (known.empty() ? "" : ", ") + entry.first;
      throw Error(where, "unknown key \"" + it.key() + "\" (known keys: " + known + ")");
    }
    try {
      f->second.read(it.value(), config);
    } catch (const std::exception& e) {  // json::exception or value_of's domain_error
      throw Error(where, "key \"" + it.key() + "\" has the wrong type: " + e.what());
    }
  }
  config.validate(where);
  return config;
}

std::filesystem::path model_data_dir() { return std::filesystem::path(OCC_MODEL_DIR); }

TokenizerConfig load_tokenizer_config(const std::string& name_or_path) {
  std::filesystem::path path(name_or_path);
  if (!std::filesystem::exists(path) && path.extension().empty()) {
    std::filesystem::path shipped = model_data_dir() / "configs" / (name_or_path + ".json");
    if (!std::filesystem::exists(shipped))
      throw Error(name_or_path, "no such config file, and no shipped config of that name in " +
                                    (model_data_dir() / "configs").string());
    path = shipped;
  }
  return TokenizerConfig::from_json(read_json_file(path), path.string());
}

std::filesystem::path default_tokenizer_weights() {
  return model_data_dir() / "weights" / "tokenizer-default.safetensors";
}

}  // namespace occ::model
