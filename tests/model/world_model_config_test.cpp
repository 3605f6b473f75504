// World-model configs, token sequences and the sampler: plain C++, no torch in this TU.
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "model/world_model.h"
#include "model/world_model_config.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace fs = std::filesystem;
using namespace occ::model;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d =
      fs::temp_directory_path() / ("occ_wm_config_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// from_json must throw an occ::Error whose message names `where` and contains `fragment`.
void expect_config_error(const std::string& text, const std::string& fragment) {
  try {
    WorldModelConfig::from_json(text, "bad.json");
    FAIL() << "accepted (expected: " << fragment << ")";
  } catch (const occ::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

const char* kSmall =
    R"({"vocab_size": 100, "dim": 32, "layers": 1, "heads": 4, "kv_heads": 2, "ffn_dim": 64,
  "scene_tokens_x": 2, "scene_tokens_y": 3,
  "vocab": {"text_tokens": 50, "scene_begin": 50, "scene_codes": 16, "query_begin": 66, "occ_begin": 72,
            "occ_end": 73}})";

}  // namespace

TEST(WorldModelConfig, ShippedConfigsParseAndValidate) {
  for (const char* name : {"wm-default", "default", "wm-paper-qa", "paper-qa", "wm-paper"}) {
    SCOPED_TRACE(name);
    const WorldModelConfig c = load_world_model_config(name);
    EXPECT_NO_THROW(c.validate(name));
    // Every shipped config has scene queries, the markers and room for all its ids.
    EXPECT_GE(c.vocab.query_begin, 0);
    EXPECT_GE(c.vocab.occ_begin, 0);
    EXPECT_EQ(c.vocab.query_begin + c.tokens_per_scene(), c.vocab_size);
  }
  const WorldModelConfig d = load_world_model_config("wm-default");
  EXPECT_EQ(d.tokens_per_scene(), 625);
  EXPECT_EQ(d.layers, 4);
  EXPECT_EQ(d.dim, 256);
}

TEST(WorldModelConfig, PaperConfigsHaveTheLlamaShapes) {
  // FACTS.md section 8: LLaMA-2-7B and LLaMA-3.1-8B.
  const WorldModelConfig qa = load_world_model_config("wm-paper-qa");
  EXPECT_EQ(qa.dim, 4096);
  EXPECT_EQ(qa.layers, 32);
  EXPECT_EQ(qa.heads, 32);
  EXPECT_EQ(qa.kv_heads, 32);
  EXPECT_EQ(qa.ffn_dim, 11008);
  EXPECT_FLOAT_EQ(qa.rope_theta, 1e4f);
  EXPECT_EQ(qa.vocab.text_tokens, 32000);
  EXPECT_EQ(qa.tokens_per_scene(), 625);
  const WorldModelConfig p = load_world_model_config("wm-paper");
  EXPECT_EQ(p.dim, 4096);
  EXPECT_EQ(p.layers, 32);
  EXPECT_EQ(p.heads, 32);
  EXPECT_EQ(p.kv_heads, 8);
  EXPECT_EQ(p.ffn_dim, 14336);
  EXPECT_FLOAT_EQ(p.rope_theta, 5e5f);
  EXPECT_EQ(p.rope_scaling.type, "llama3");
  EXPECT_FLOAT_EQ(p.rope_scaling.factor, 8);
  EXPECT_EQ(p.rope_scaling.original_max_positions, 8192);
  EXPECT_EQ(p.vocab.text_tokens, 128256);
  EXPECT_EQ(p.tokens_per_scene(), 2500);
}

TEST(WorldModelConfig, JsonRoundTrip) {
  const WorldModelConfig a = load_world_model_config("wm-paper");
  const WorldModelConfig b = WorldModelConfig::from_json(a.to_json(), "round-trip");
  EXPECT_EQ(a.to_json(), b.to_json());
  EXPECT_EQ(a.decoder_difference(b), "");
}

TEST(WorldModelConfig, RejectsBadConfigsNamingTheKey) {
  expect_config_error("{", "not valid JSON");
  expect_config_error(R"({"dimm": 3})", "unknown key \"dimm\"");
  expect_config_error(R"({"rope_scaling": {"kind": "llama3"}})",
                      "unknown key \"rope_scaling.kind\"");
  expect_config_error(R"({"dim": "wide"})", "key \"dim\" has the wrong type");
  expect_config_error(R"({"vocab_size": 100, "heads": 3, "dim": 256})", "not divisible by heads");
  expect_config_error(R"({"vocab_size": 100, "heads": 4, "kv_heads": 3})",
                      "not a multiple of kv_heads");
  expect_config_error(R"({"vocab_size": 100, "rope_scaling": {"type": "yarn"}})",
                      "rope_scaling.type");
  expect_config_error(R"({"vocab_size": 0})", "vocab_size must be positive");
  // Id ranges outside the vocabulary or on top of each other.
  expect_config_error(R"({"vocab_size": 100, "scene_tokens_x": 2, "scene_tokens_y": 2,
      "vocab": {"text_tokens": 50, "scene_begin": 90, "scene_codes": 16}})",
                      "outside the vocabulary");
  expect_config_error(R"({"vocab_size": 100, "scene_tokens_x": 2, "scene_tokens_y": 2,
      "vocab": {"text_tokens": 50, "scene_begin": 40, "scene_codes": 16}})",
                      "overlaps");
  expect_config_error(R"({"vocab_size": 100, "scene_tokens_x": 2, "scene_tokens_y": 2,
      "vocab": {"text_tokens": 50, "scene_begin": 50, "scene_codes": 16, "occ_begin": 60}})",
                      "overlaps");
}

TEST(WorldModelConfig, DecoderDifferenceNamesTheKey) {
  WorldModelConfig a = WorldModelConfig::from_json(kSmall, "small");
  WorldModelConfig b = a;
  b.attention_chunk = 7;  // not part of the decoder's weights
  b.spatial_attention = false;
  EXPECT_EQ(a.decoder_difference(b), "");
  b.kv_heads = 4;
  EXPECT_EQ(a.decoder_difference(b), "kv_heads");
  b = a;
  b.rope_scaling.type = "llama3";
  EXPECT_EQ(a.decoder_difference(b), "rope_scaling.type");
}

TEST(WorldModelConfig, ReadsHuggingFaceConfigJson) {
  const fs::path dir = temp_dir("hf");
  occ::write_text_atomic(dir / "config.json", R"({
    "architectures": ["LlamaForCausalLM"], "model_type": "llama", "hidden_size": 64,
    "intermediate_size": 160, "num_hidden_layers": 2, "num_attention_heads": 4, "num_key_value_heads": 2,
    "rms_norm_eps": 1e-05, "rope_theta": 500000.0, "vocab_size": 300, "max_position_embeddings": 2048,
    "tie_word_embeddings": false, "bos_token_id": 1, "eos_token_id": [2, 3],
    "rope_scaling": {"factor": 8.0, "low_freq_factor": 1.0, "high_freq_factor": 4.0,
                     "original_max_position_embeddings": 8192, "rope_type": "llama3"}})");
  const WorldModelConfig c = world_model_config_from_hf(dir / "config.json");
  EXPECT_EQ(c.dim, 64);
  EXPECT_EQ(c.layers, 2);
  EXPECT_EQ(c.heads, 4);
  EXPECT_EQ(c.kv_heads, 2);
  EXPECT_EQ(c.ffn_dim, 160);
  EXPECT_EQ(c.vocab_size, 300);
  EXPECT_EQ(c.max_positions, 2048);
  EXPECT_FLOAT_EQ(c.norm_eps, 1e-5f);
  EXPECT_FLOAT_EQ(c.rope_theta, 5e5f);
  EXPECT_EQ(c.rope_scaling.type, "llama3");
  EXPECT_EQ(c.rope_scaling.original_max_positions, 8192);
  EXPECT_EQ(c.vocab.text_tokens, 300);
  EXPECT_EQ(c.vocab.bos, 1);
  EXPECT_FALSE(c.spatial_attention);

  occ::write_text_atomic(dir / "config.json", R"({"model_type": "llama", "hidden_size": 64,
    "num_hidden_layers": 2, "num_attention_heads": 4, "vocab_size": 300})");
  try {
    world_model_config_from_hf(dir / "config.json");
    FAIL() << "accepted a config.json without intermediate_size";
  } catch (const occ::Error& e) {
    EXPECT_NE(std::string(e.what()).find("config.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intermediate_size"), std::string::npos) << e.what();
  }
  occ::write_text_atomic(dir / "config.json", R"({"model_type": "mistral", "hidden_size": 64})");
  EXPECT_THROW(world_model_config_from_hf(dir / "config.json"), occ::Error);
  fs::remove_all(dir);
}

TEST(TokenSequence, QueriesTakeThePositionsOfTheSceneTheyPredict) {
  const WorldModelConfig c = WorldModelConfig::from_json(kSmall, "small");
  TokenSequence s;
  s.append(3);                               // text
  s.append(c.vocab.occ_begin);               // <occ> at position 1
  s.append_queries(c.vocab.query_begin, 6);  // positions 2..7, block 0
  s.append_scene({50, 51, 52, 53, 54, 55});  // positions 2..7, block 1
  s.append(c.vocab.occ_end);                 // position 8
  ASSERT_EQ(s.size(), 15u);
  EXPECT_EQ(s.positions, (std::vector<int32_t>{0, 1, 2, 3, 4, 5, 6, 7, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(s.block, (std::vector<int32_t>{-1, -1, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, -1}));
  EXPECT_EQ(s.query, (std::vector<uint8_t>{0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_NO_THROW(s.validate(c, "seq"));

  TokenSequence bad = s;
  bad.ids[4] = 100;
  EXPECT_THROW(bad.validate(c, "seq"), occ::Error);
  bad = s;
  bad.block[14] = 0;  // block 0 resumed after block 1
  EXPECT_THROW(bad.validate(c, "seq"), occ::Error);
  bad = s;
  bad.query[9] = 1;  // a query inside a scene block
  EXPECT_THROW(bad.validate(c, "seq"), occ::Error);
  bad = s;
  bad.positions.pop_back();
  EXPECT_THROW(bad.validate(c, "seq"), occ::Error);
}

TEST(Sampler, GreedySampledTopKTopP) {
  const std::vector<float> logits{0.0f, 2.0f, 1.0f, 2.0f, -1.0f};
  Sampler greedy;
  EXPECT_EQ(greedy.pick(logits.data(), 0, 5), 1);  // tie of 1 and 3: the lower id
  EXPECT_EQ(greedy.pick(logits.data(), 2, 5), 3);  // restricted range
  // top_k 1 is greedy whatever the temperature.
  Sampler top1({1.0f, 1, 1.0f, 7});
  for (int i = 0; i < 20; ++i) EXPECT_EQ(top1.pick(logits.data(), 0, 5), 1);
  // top_k 2: only ids 1 and 3 appear, both often; the same seed gives the same draws.
  Sampler a({1.0f, 2, 1.0f, 42}), b({1.0f, 2, 1.0f, 42});
  std::map<int, int> counts;
  for (int i = 0; i < 400; ++i) {
    const int x = a.pick(logits.data(), 0, 5);
    EXPECT_EQ(x, b.pick(logits.data(), 0, 5));
    ++counts[x];
  }
  EXPECT_EQ(counts.size(), 2u);
  EXPECT_GT(counts[1], 120);
  EXPECT_GT(counts[3], 120);
  // top_p: p = softmax = {0.053, 0.392, 0.144, 0.392, 0.020}; 0.3 keeps id 1 alone (ties: lower
  // id first), 0.6 keeps ids 1 and 3.
  Sampler nucleus({1.0f, 0, 0.3f, 1}), nucleus2({1.0f, 0, 0.6f, 1});
  std::map<int, int> two;
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(nucleus.pick(logits.data(), 0, 5), 1);
    ++two[nucleus2.pick(logits.data(), 0, 5)];
  }
  EXPECT_EQ(two.size(), 2u);
  EXPECT_GT(two[3], 50);
  // Full sampling reaches every id; a very low temperature is nearly greedy.
  Sampler full({1.0f, 0, 1.0f, 3});
  std::map<int, int> seen;
  for (int i = 0; i < 2000; ++i) ++seen[full.pick(logits.data(), 0, 5)];
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_THROW(Sampler({-1.0f, 0, 1.0f, 0}), occ::Error);
  EXPECT_THROW(Sampler({1.0f, 0, 0.0f, 0}), occ::Error);
  EXPECT_THROW(greedy.pick(logits.data(), 3, 3), occ::Error);
}
