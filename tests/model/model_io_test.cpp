// Plain-C++ model IO: safetensors, tokenizer configs, token grids. No torch in this TU.
#include <cstring>
#include <filesystem>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>

#include "model/safetensors.h"
#include "model/token_io.h"
#include "model/tokenizer_config.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace fs = std::filesystem;
using namespace occ::model;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("occ_model_io_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TensorData random_tensor(DType dtype, std::vector<int64_t> shape, uint32_t seed) {
  TensorData t;
  t.dtype = dtype;
  t.shape = std::move(shape);
  t.bytes.resize(size_t(t.element_count()) * dtype_size(dtype));
  std::mt19937 rng(seed);
  for (auto& b : t.bytes) b = uint8_t(rng());
  return t;
}

// A header built by hand, to feed the parser malformed input.
std::vector<uint8_t> with_header(const std::string& json, size_t body_bytes) {
  std::vector<uint8_t> out(8 + json.size() + body_bytes, 0);
  const uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out[size_t(i)] = uint8_t(n >> (8 * i));
  std::memcpy(out.data() + 8, json.data(), json.size());
  return out;
}

void expect_rejected(const std::vector<uint8_t>& bytes, const std::string& fragment) {
  try {
    parse_safetensors(bytes.data(), bytes.size(), "bad.safetensors");
    FAIL() << "accepted a malformed file (expected: " << fragment << ")";
  } catch (const occ::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.safetensors"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(SafeTensors, RoundTripIsBitExact) {
  SafeTensors st;
  st.tensors["encoder.weight"] = random_tensor(DType::F32, {3, 5}, 1);
  st.tensors["codebook"] = random_tensor(DType::F16, {7, 2}, 2);
  st.tensors["bias_index"] = random_tensor(DType::I64, {4}, 3);
  st.tensors["scalar"] = random_tensor(DType::F32, {}, 4);
  st.tensors["empty"] = random_tensor(DType::BF16, {0, 3}, 5);
  st.metadata = {{"format", "x"}, {"config", "{\"a\": [1, 2]}"}};
  const fs::path path = temp_dir("rt") / "w.safetensors";
  write_safetensors(path, st);
  const SafeTensors back = read_safetensors(path);
  ASSERT_EQ(back.tensors.size(), st.tensors.size());
  for (const auto& [name, t] : st.tensors) {
    const TensorData& b = back.tensors.at(name);
    EXPECT_EQ(b.dtype, t.dtype) << name;
    EXPECT_EQ(b.shape, t.shape) << name;
    EXPECT_EQ(b.bytes, t.bytes) << name;
  }
  EXPECT_EQ(back.metadata, st.metadata);
  // Serialising what was read gives the same bytes: the format is canonical here.
  EXPECT_EQ(serialize_safetensors(back), serialize_safetensors(st));
  // The header is 8-byte aligned and data offsets are relative to its end (FACTS.md section 8).
  const std::string raw = occ::read_file(path);
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= uint64_t(uint8_t(raw[size_t(i)])) << (8 * i);
  EXPECT_EQ(n % 8, 0u);
  EXPECT_EQ(raw.size(), 8 + n + 15 * 4 + 14 * 2 + 4 * 8 + 4);
  fs::remove_all(path.parent_path());
}

TEST(SafeTensors, MalformedHeadersAreRejected) {
  expect_rejected({1, 2, 3}, "too short");
  expect_rejected(with_header("{}", 0).size() ? std::vector<uint8_t>{255, 255, 255, 255, 0, 0, 0, 0, '{', '}'} : std::vector<uint8_t>{},
                  "exceeds the file");
  expect_rejected(with_header("{\"a\": ", 0), "not valid JSON");
  expect_rejected(with_header("[1, 2]", 0), "not a JSON object");
  expect_rejected(with_header(R"({"w": {"dtype": "F32", "shape": [2]}})", 8), "needs dtype, shape and data_offsets");
  expect_rejected(with_header(R"({"w": {"dtype": "Q7", "shape": [2], "data_offsets": [0, 8]}})", 8), "unsupported dtype");
  expect_rejected(with_header(R"({"w": {"dtype": "F32", "shape": [-2], "data_offsets": [0, 8]}})", 8), "not a non-negative integer");
  expect_rejected(with_header(R"({"w": {"dtype": "F32", "shape": [2], "data_offsets": [0, 16]}})", 8), "outside");
  expect_rejected(with_header(R"({"w": {"dtype": "F32", "shape": [3], "data_offsets": [0, 8]}})", 8), "need");
  expect_rejected(with_header(R"({"w": {"dtype": "F32", "shape": [2], "data_offsets": [8, 0]}})", 8), "outside");
  expect_rejected(with_header(R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},
                                  "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})", 12), "overlap");
  expect_rejected(with_header(R"({"__metadata__": {"k": 3}})", 0), "not a string");
}

TEST(SafeTensors, MissingFileNamesIt) {
  EXPECT_THROW(read_safetensors("/nonexistent/w.safetensors"), occ::Error);
}

TEST(TokenizerConfig, ShippedConfigsLoadAndHaveThePaperSizes) {
  const TokenizerConfig paper = load_tokenizer_config("paper");
  EXPECT_EQ(paper.tokens_x(), 50);
  EXPECT_EQ(paper.latent_channels, 256);
  EXPECT_EQ(paper.codebook_size, 2048);
  const TokenizerConfig qa = load_tokenizer_config("paper-qa");
  EXPECT_EQ(qa.tokens_x(), 25);
  EXPECT_EQ(qa.tokens_y(), 25);
  const TokenizerConfig def = load_tokenizer_config("default");
  EXPECT_EQ(def.tokens_x(), 25);
  // The paper's loss weights are the default.
  EXPECT_EQ(def.w_ce_geo, 10);
  EXPECT_EQ(def.w_lovasz_geo, 5);
  EXPECT_EQ(def.w_ce_sem, 10);
  EXPECT_EQ(def.w_lovasz_sem, 5);
  EXPECT_EQ(def.w_embed, 5);
  // to_json / from_json round trip.
  const TokenizerConfig back = TokenizerConfig::from_json(def.to_json(), "round trip");
  EXPECT_EQ(back.to_json(), def.to_json());
}

TEST(TokenizerConfig, BadConfigsAreRejectedClearly) {
  auto message = [](const std::string& json) {
    try {
      TokenizerConfig::from_json(json, "cfg.json");
    } catch (const occ::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(R"({"codebok_size": 512})").find("unknown key \"codebok_size\""), std::string::npos);
  EXPECT_NE(message(R"({"downsample": 3})").find("power of two"), std::string::npos);
  EXPECT_NE(message(R"({"grid_x": 100, "downsample": 64, "encoder_channels": [1,2,3,4,5,6,7], "decoder_channels": [1,2,3,4,5,6]})")
                .find("not divisible"),
            std::string::npos);
  EXPECT_NE(message(R"({"encoder_channels": [32, 64]})").find("encoder_channels needs"), std::string::npos);
  EXPECT_NE(message(R"({"swin_window": 7})").find("swin_window"), std::string::npos);
  EXPECT_NE(message(R"({"swin_heads": 3})").find("not divisible by swin_heads"), std::string::npos);
  EXPECT_NE(message(R"({"codebook_size": "many"})").find("wrong type"), std::string::npos);
  EXPECT_NE(message(R"({"codebook_size": 0})").find("codebook_size must be positive"), std::string::npos);
  EXPECT_NE(message(R"({"sem_class_weights": [1, 2]})").find("sem_class_weights needs 17 entries"), std::string::npos);
  EXPECT_NE(message(R"({"geo_class_weights": [1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,-1]})").find("geo_class_weights entries must be >= 0"),
            std::string::npos);
  EXPECT_NE(message("[1]").find("JSON object"), std::string::npos);
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message("{}").find("accepted"), std::string::npos);
  EXPECT_THROW(load_tokenizer_config("no-such-config"), occ::Error);
}

TEST(TokenizerConfig, LossWeightsAreNotPartOfTheArchitecture) {
  const TokenizerConfig def = load_tokenizer_config("default");
  EXPECT_TRUE(def.sem_class_weights.empty());
  EXPECT_TRUE(def.geo_class_weights.empty());
  const TokenizerConfig balanced = load_tokenizer_config("default-balanced");
  ASSERT_EQ(balanced.sem_class_weights.size(), 17u);
  ASSERT_EQ(balanced.geo_class_weights.size(), 17u);
  EXPECT_EQ(def.architecture_difference(balanced), "");
  EXPECT_EQ(TokenizerConfig::from_json(balanced.to_json(), "round trip").to_json(), balanced.to_json());
  TokenizerConfig other = def;
  other.decoder_channels[1] = 80;
  EXPECT_EQ(def.architecture_difference(other), "decoder_channels");
  TokenizerConfig taken = def;
  taken.take_tunable_keys(balanced);
  EXPECT_EQ(taken.sem_class_weights, balanced.sem_class_weights);
  EXPECT_EQ(taken.name, "default");
}

TEST(TokenIo, FrameAndCacheRoundTrip) {
  const fs::path dir = temp_dir("tok");
  TokenGrid t;
  t.height = 3;
  t.width = 4;
  for (int i = 0; i < 12; ++i) t.codes.push_back(i * 37 % 511);
  write_token_npy(dir / "a.npy", t, 512);
  const TokenGrid back = read_token_npy(dir / "a.npy");
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.width, 4);
  EXPECT_EQ(back.codes, t.codes);
  EXPECT_EQ(occ::read_file(dir / "a.npy").substr(0, 6), "\x93NUMPY");
  EXPECT_NE(occ::read_file(dir / "a.npy").find("'<i2'"), std::string::npos);  // int16 for K <= 32768
  write_token_npy(dir / "b.npy", t, 70000);
  EXPECT_NE(occ::read_file(dir / "b.npy").find("'<i4'"), std::string::npos);
  EXPECT_EQ(read_token_npy(dir / "b.npy").codes, t.codes);

  TokenCache c;
  c.height = 3;
  c.width = 4;
  c.codebook_size = 512;
  c.tokenizer = "w.safetensors";
  for (int r = 0; r < 2; ++r) {
    c.scenes.push_back("scene-000" + std::to_string(r));
    c.samples.push_back("tok" + std::to_string(r));
    c.codes.insert(c.codes.end(), t.codes.begin(), t.codes.end());
  }
  write_token_cache(dir / "cache", c);
  const TokenCache cb = read_token_cache(dir / "cache");
  EXPECT_EQ(cb.rows(), 2u);
  EXPECT_EQ(cb.codes, c.codes);
  EXPECT_EQ(cb.find("scene-0001", "tok1"), 1);
  EXPECT_EQ(cb.find("scene-0001", "tok0"), -1);
  EXPECT_EQ(cb.row(1).codes, t.codes);
  fs::remove_all(dir);
}
