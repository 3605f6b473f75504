// World-model numerics: the attention rule, chunked attention against naive attention (values and
// gradients), the forward pass against an independent numpy LLaMA (tests/model/llama_reference.py)
// on tiny Hugging Face checkpoints written here, KV-cached generation against full recompute,
// scene queries, LoRA, weight files and the errors bad checkpoints get.
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "model/safetensors.h"
#include "model/world_model.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"

namespace fs = std::filesystem;
using namespace occ::model;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("occ_wm_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A tiny LLaMA-3-like decoder: GQA (4 heads over 2 KV heads), llama3 RoPE scaling with an
// original context of 64 so that all three frequency bands occur at hd = 12.
nlohmann::json tiny_hf_config(bool tied = false) {
  return {{"architectures", {"LlamaForCausalLM"}},
          {"model_type", "llama"},
          {"hidden_size", 48},
          {"intermediate_size", 80},
          {"num_hidden_layers", 2},
          {"num_attention_heads", 4},
          {"num_key_value_heads", 2},
          {"rms_norm_eps", 1e-5},
          {"rope_theta", 500000.0},
          {"vocab_size", 61},
          {"max_position_embeddings", 1024},
          {"tie_word_embeddings", tied},
          {"rope_scaling",
           {{"rope_type", "llama3"},
            {"factor", 8.0},
            {"low_freq_factor", 1.0},
            {"high_freq_factor", 4.0},
            {"original_max_position_embeddings", 64}}}};
}

// Random weights in Hugging Face names (norm gains near 1, not 1, so that they matter).
SafeTensors random_hf_weights(const WorldModelConfig& config, DType dtype, uint64_t seed) {
  LlamaNet net(config, torch::TensorOptions(), true, seed);
  torch::NoGradGuard no_grad;
  torch::manual_seed(seed);
  for (auto& p : net->named_parameters()) {
    if (p.value().dim() == 1)
      p.value().copy_(1 + 0.2 * torch::randn_like(p.value()));
    else
      p.value().normal_(0, 0.3);
  }
  SafeTensors st;
  for (const auto& p : net->named_parameters())
    st.tensors[p.key()] = tensor_to_data(p.value(), dtype);
  st.metadata["format"] = "pt";
  return st;
}

// Writes config.json and the weights, in one file or sharded over two with an index.
fs::path write_hf_folder(const std::string& name, const nlohmann::json& config,
                         const SafeTensors& st, bool sharded) {
  const fs::path dir = temp_dir(name);
  occ::write_text_atomic(dir / "config.json", config.dump(2));
  if (!sharded) {
    write_safetensors(dir / "model.safetensors", st);
    return dir;
  }
  SafeTensors a, b;
  nlohmann::json map = nlohmann::json::object();
  size_t i = 0;
  for (const auto& [n, t] : st.tensors) {
    const bool first = (i++ % 2) == 0;
    (first ? a : b).tensors[n] = t;
    map[n] = first ? "model-00001-of-00002.safetensors" : "model-00002-of-00002.safetensors";
  }
  write_safetensors(dir / "model-00001-of-00002.safetensors", a);
  write_safetensors(dir / "model-00002-of-00002.safetensors", b);
  occ::write_text_atomic(
      dir / "model.safetensors.index.json",
      nlohmann::json{{"metadata", {{"total_size", 0}}}, {"weight_map", map}}.dump(2));
  return dir;
}

// The numpy reference's logits (T, V) for `seq`.
torch::Tensor numpy_logits(const fs::path& model_dir, const TokenSequence& seq, bool spatial) {
  const fs::path work = model_dir / "reference";
  fs::create_directories(work);
  nlohmann::json j{{"ids", seq.ids},
                   {"positions", seq.positions},
                   {"block", seq.block},
                   {"query", std::vector<int>(seq.query.begin(), seq.query.end())},
                   {"spatial", spatial}};
  occ::write_text_atomic(work / "seq.json", j.dump());
  // Debian's interpreter: python3-numpy is a declared dependency (scripts/install-deps.sh), so a
  // missing numpy fails the test instead of skipping it.
  const std::string cmd =
      "/usr/bin/python3 " +
      (fs::path(OCC_SOURCE_DIR) / "tests" / "model" / "llama_reference.py").string() + " " +
      model_dir.string() + " " + (work / "seq.json").string() + " " +
      (work / "logits.npy").string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const occ::NpyArray a = occ::read_npy(work / "logits.npy");
  EXPECT_EQ(a.descr, "<f8");
  auto t = torch::empty({int64_t(a.shape.at(0)), int64_t(a.shape.at(1))}, torch::kDouble);
  std::memcpy(t.data_ptr(), a.data.data(), a.data.size());
  return t;
}

torch::Tensor to_tensor(const Matrix& m) {
  return torch::from_blob(const_cast<float*>(m.values.data()), {m.rows, m.cols}, torch::kFloat)
      .to(torch::kDouble);
}

double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a.to(torch::kDouble) - b.to(torch::kDouble)).abs().max().item<double>();
}

// A sequence with text, `scenes` scenes (the first predicted by a query block with ids from
// `first_query`) and text between and after.
TokenSequence structured_sequence(int scene, int vocab, int first_query, int scenes = 2) {
  TokenSequence s;
  for (int i = 0; i < 7; ++i) s.append((5 * i + 3) % vocab);
  s.append(11);  // stands in for <occ>
  s.append_queries(first_query, scene);
  for (int k = 0; k < scenes; ++k) {
    std::vector<int32_t> ids;
    for (int i = 0; i < scene; ++i) ids.push_back(((7 + 2 * k) * i + k + 1) % vocab);
    if (k > 0) s.append({12, 13, 11});
    s.append_scene(ids);
  }
  s.append({12, 9, 4, 8});
  return s;
}

// A small world-model config with scenes of 2 x 3 tokens and a vocabulary that has them all.
WorldModelConfig tiny_world_config(bool spatial) {
  WorldModelConfig c =
      WorldModelConfig::from_json(R"({"name": "tiny-wm", "vocab_size": 64, "dim": 32,
    "layers": 2, "heads": 4, "kv_heads": 2, "ffn_dim": 64, "scene_tokens_x": 2, "scene_tokens_y": 3,
    "attention_chunk": 4, "init_std": 0.2,
    "vocab": {"text_tokens": 30, "scene_begin": 30, "scene_codes": 16, "action_begin": 46, "action_bins": 4,
              "bos": 50, "eos": 51, "occ_begin": 52, "occ_end": 53, "act_begin": 54, "act_end": 55,
              "query_begin": 56}})",
                                  "tiny-wm");
  c.spatial_attention = spatial;
  return c;
}

MaskInputs mask_of(const TokenSequence& s, bool spatial) {
  const auto layout = make_layout({&s}, torch::kCPU);
  return MaskInputs{layout.block, layout.block, layout.query, spatial};
}

void expect_error(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    FAIL() << "no error (expected: " << fragments.front() << ")";
  } catch (const occ::Error& e) {
    for (const std::string& frag : fragments)
      EXPECT_NE(std::string(e.what()).find(frag), std::string::npos)
          << e.what() << "\n(expected: " << frag << ")";
  }
}

}  // namespace

TEST(SpatialAttention, MaskFollowsTheRule) {
  TokenSequence s;
  s.append({1, 2});              // 0, 1: text
  s.append(3);                   // 2: <occ>
  s.append_queries(40, 3);       // 3..5: queries of the first scene
  s.append_scene({20, 21, 22});  // 6..8: first scene
  s.append({4, 3});              // 9: </occ>, 10: <occ>
  s.append_scene({23, 24, 25});  // 11..13: second scene
  s.append(5);                   // 14: text
  const auto allowed = attention_allowed(mask_of(s, true), 0, int64_t(s.size()))[0];  // (T, T)
  auto a = [&](int i, int j) { return allowed[i][j].item<bool>(); };
  // A scene token sees the rest of its scene, earlier or later, and what came before.
  EXPECT_TRUE(a(6, 8));
  EXPECT_TRUE(a(8, 6));
  EXPECT_TRUE(a(7, 2));
  EXPECT_TRUE(a(11, 8));
  // ... and nothing of the next scene, nor the text after it.
  EXPECT_FALSE(a(8, 11));
  EXPECT_FALSE(a(6, 9));
  // Queries: see the context and each other (both ways), not the scene after them; nothing else
  // sees them.
  EXPECT_TRUE(a(3, 2));
  EXPECT_TRUE(a(3, 5));
  EXPECT_FALSE(a(5, 6));
  for (int i = 6; i < 15; ++i)
    for (int j = 3; j < 6; ++j) EXPECT_FALSE(a(i, j)) << i << " sees query " << j;
  // Text is causal.
  EXPECT_TRUE(a(1, 0));
  EXPECT_FALSE(a(0, 1));
  EXPECT_TRUE(a(14, 13));
  EXPECT_FALSE(a(9, 10));
  // Without spatial attention a scene is causal in its flattened order; queries stay hidden.
  const auto causal = attention_allowed(mask_of(s, false), 0, int64_t(s.size()))[0];
  EXPECT_FALSE(causal[6][8].item<bool>());
  EXPECT_TRUE(causal[8][6].item<bool>());
  EXPECT_FALSE(causal[3][5].item<bool>());
  EXPECT_FALSE(causal[7][4].item<bool>());
  EXPECT_TRUE(causal[4][3].item<bool>());
}

TEST(SpatialAttention, ChunkedEqualsNaiveValuesAndGradients) {
  torch::manual_seed(3);
  const TokenSequence s = structured_sequence(6, 61, 40);
  const int64_t T = int64_t(s.size()), B = 2, H = 3, hd = 8;
  for (bool spatial : {true, false}) {
    SCOPED_TRACE(spatial ? "spatial" : "causal");
    // Batch row 2 is another structure: all causal.
    TokenSequence plain;
    for (int64_t i = 0; i < T; ++i) plain.append(int32_t(i % 50));
    const auto layout = make_layout({&s, &plain}, torch::kCPU);
    const MaskInputs m{layout.block, layout.block, layout.query, spatial};
    auto opts = torch::TensorOptions(torch::kDouble).requires_grad(true);
    auto q = torch::randn({B, H, T, hd}, opts), k = torch::randn({B, H, T, hd}, opts),
         v = torch::randn({B, H, T, hd}, opts);
    const auto w = torch::randn({B, H, T, hd}, torch::kDouble);  // a loss that weighs every output
    const auto naive = naive_attention(q, k, v, m);
    const auto g_naive = torch::autograd::grad({(naive * w).sum()}, {q, k, v});
    for (int64_t chunk : {1, 5, 16, 1000}) {
      SCOPED_TRACE(chunk);
      const auto out = chunked_attention(q, k, v, m, chunk);
      EXPECT_LT(max_abs_diff(out, naive), 1e-12);
      const auto g = torch::autograd::grad({(out * w).sum()}, {q, k, v});
      for (int i = 0; i < 3; ++i)
        EXPECT_LT(max_abs_diff(g[size_t(i)], g_naive[size_t(i)]), 1e-11) << "grad " << i;
    }
    // Rows after a cache: the last 9 tokens as queries against all keys.
    const int64_t Tq = 9;
    const MaskInputs tail{layout.block.narrow(1, T - Tq, Tq), layout.block, layout.query, spatial};
    const auto qt = q.narrow(2, T - Tq, Tq);
    EXPECT_LT(max_abs_diff(chunked_attention(qt, k, v, tail, 4), naive.narrow(2, T - Tq, Tq)),
              1e-12);
  }
  // float32 with a bf16-free path: the same within float rounding.
  auto q = torch::randn({1, 2, T, hd}), k = torch::randn({1, 2, T, hd}),
       v = torch::randn({1, 2, T, hd});
  const MaskInputs m = mask_of(s, true);
  EXPECT_LT(max_abs_diff(chunked_attention(q, k, v, m, 7), naive_attention(q, k, v, m)), 1e-5);
}

TEST(LlamaForward, MatchesNumpyReferenceOnHuggingFaceCheckpoints) {
  const nlohmann::json cfg = tiny_hf_config();
  const fs::path probe = temp_dir("probe");
  occ::write_text_atomic(probe / "config.json", cfg.dump());
  const WorldModelConfig hf = world_model_config_from_hf(probe / "config.json");
  fs::remove_all(probe);

  TokenSequence plain;
  for (int i = 0; i < 9; ++i) plain.append((11 * i + 4) % 61);
  // A long structured sequence (several attention chunks of 256 rows, positions past 64, the
  // original context of the llama3 scaling).
  const TokenSequence structured = structured_sequence(60, 61, 0, 4);
  ASSERT_GT(structured.size(), 300u);

  struct Case {
    const char* name;
    DType dtype;
    bool sharded;
  };
  for (const Case& c : {Case{"f32", DType::F32, false}, Case{"bf16-sharded", DType::BF16, true},
                        Case{"f16", DType::F16, false}}) {
    SCOPED_TRACE(c.name);
    const fs::path dir = write_hf_folder(std::string("hf_") + c.name, cfg,
                                         random_hf_weights(hf, c.dtype, 7), c.sharded);
    WorldModel model = WorldModel::load_hf(dir);
    EXPECT_EQ(model.config().dim, 48);
    const torch::Tensor ref_plain = numpy_logits(dir, plain, false);
    const torch::Tensor got_plain = to_tensor(model.forward_logits(plain));
    ASSERT_EQ(got_plain.sizes(), ref_plain.sizes());
    const double scale = ref_plain.abs().max().item<double>();
    EXPECT_GT(scale, 1.0);  // non-trivial logits
    // float32 against float64: relative 2e-5 of the largest logit.
    EXPECT_LT(max_abs_diff(got_plain, ref_plain), 2e-5 * scale);

    model.set_spatial_attention(true);
    const torch::Tensor ref_s = numpy_logits(dir, structured, true);
    const torch::Tensor got_s = to_tensor(model.forward_logits(structured));
    EXPECT_LT(max_abs_diff(got_s, ref_s), 2e-5 * ref_s.abs().max().item<double>());
    // The spatial rule matters here: the causal reference differs.
    const torch::Tensor ref_c = numpy_logits(dir, structured, false);
    EXPECT_GT(max_abs_diff(ref_c, ref_s), 1e-2);

    if (c.dtype == DType::BF16) {
      // bf16 weights and matmuls (RMSNorm, softmax and logits in float32): close, not equal.
      WorldModel half = WorldModel::load_hf(dir, ModelOptions{"cpu", "bfloat16"});
      const torch::Tensor got = to_tensor(half.forward_logits(plain));
      EXPECT_LT(max_abs_diff(got, ref_plain), 0.05 * scale);
      EXPECT_GT(max_abs_diff(got, ref_plain), 1e-6);  // it did run in bf16
    }
    fs::remove_all(dir);
  }
}

TEST(LlamaForward, TiedEmbeddingsAndVocabularyExtension) {
  const nlohmann::json cfg = tiny_hf_config(/*tied=*/true);
  const fs::path probe = temp_dir("probe_tied");
  occ::write_text_atomic(probe / "config.json", cfg.dump());
  const WorldModelConfig hf = world_model_config_from_hf(probe / "config.json");
  fs::remove_all(probe);
  EXPECT_TRUE(hf.tie_embeddings);
  SafeTensors st = random_hf_weights(hf, DType::F32, 9);
  EXPECT_EQ(st.tensors.count("lm_head.weight"), 0u);
  const fs::path dir = write_hf_folder("hf_tied", cfg, st, false);
  TokenSequence plain;
  for (int i = 0; i < 6; ++i) plain.append((13 * i + 2) % 61);
  WorldModel base = WorldModel::load_hf(dir);
  EXPECT_LT(max_abs_diff(to_tensor(base.forward_logits(plain)), numpy_logits(dir, plain, false)),
            1e-4);

  // Extended by scene codes, queries and markers: the text rows' logits are unchanged, the new
  // embedding rows are the old mean plus small noise.
  WorldModelConfig target = hf;
  target.name = "extended";
  target.vocab_size = 61 + 8 + 6 + 2;
  target.scene_tokens_x = 2;
  target.scene_tokens_y = 3;
  target.vocab.scene_begin = 61;
  target.vocab.scene_codes = 8;
  target.vocab.query_begin = 69;
  target.vocab.occ_begin = 75;
  target.vocab.occ_end = 76;
  WorldModel ext = WorldModel::load_hf(dir, {}, &target, 5);
  EXPECT_EQ(ext.config().vocab_size, 77);
  const torch::Tensor a = to_tensor(base.forward_logits(plain)),
                      b = to_tensor(ext.forward_logits(plain));
  EXPECT_LT(max_abs_diff(b.narrow(1, 0, 61), a), 1e-6);
  const auto emb = WorldModelAccess::net(ext)->model->embed_tokens->weight.detach();
  const auto old_mean = emb.narrow(0, 0, 61).mean(0), new_rows = emb.narrow(0, 61, 16);
  const auto old_std = emb.narrow(0, 0, 61).std(0);
  EXPECT_LT((new_rows.mean(0) - old_mean).abs().max().item<double>(),
            0.1 * old_std.max().item<double>());
  EXPECT_GT((new_rows[0] - new_rows[1]).abs().max().item<double>(), 0.0);  // not all equal
  EXPECT_LT((new_rows - old_mean).abs().max().item<double>(), 0.6 * old_std.max().item<double>());

  // A config whose decoder differs from the checkpoint's: the error names config.json and the key.
  WorldModelConfig other = target;
  other.kv_heads = 4;
  expect_error([&] { WorldModel::load_hf(dir, {}, &other); }, {"config.json", "kv_heads"});
  other = target;
  other.vocab.text_tokens = 50;
  other.vocab.scene_begin = 50;
  other.vocab_size = 77 - 11;
  other.vocab.query_begin = 58;
  other.vocab.occ_begin = 64;
  other.vocab.occ_end = 65;
  expect_error([&] { WorldModel::load_hf(dir, {}, &other); }, {"config.json"});
  fs::remove_all(dir);
}

TEST(LlamaForward, BadCheckpointsNameTheFileAndTensor) {
  const nlohmann::json cfg = tiny_hf_config();
  const fs::path probe = temp_dir("probe_bad");
  occ::write_text_atomic(probe / "config.json", cfg.dump());
  const WorldModelConfig hf = world_model_config_from_hf(probe / "config.json");
  fs::remove_all(probe);
  const SafeTensors good = random_hf_weights(hf, DType::F32, 1);

  SafeTensors missing = good;
  missing.tensors.erase("model.layers.1.mlp.up_proj.weight");
  fs::path dir = write_hf_folder("bad_missing", cfg, missing, false);
  expect_error([&] { WorldModel::load_hf(dir); },
               {"model.safetensors", "missing tensor model.layers.1.mlp.up_proj.weight"});
  fs::remove_all(dir);

  SafeTensors sharded_missing = good;
  sharded_missing.tensors.erase("model.norm.weight");
  dir = write_hf_folder("bad_sharded", cfg, sharded_missing, true);
  expect_error([&] { WorldModel::load_hf(dir); },
               {"model.safetensors.index.json", "missing tensor model.norm.weight"});
  fs::remove_all(dir);

  SafeTensors wrong_dtype = good;
  TensorData& t = wrong_dtype.tensors["model.layers.0.self_attn.k_proj.weight"];
  t.dtype = DType::I32;  // same byte count as F32
  dir = write_hf_folder("bad_dtype", cfg, wrong_dtype, false);
  expect_error([&] { WorldModel::load_hf(dir); },
               {"model.safetensors", "k_proj.weight", "dtype I32"});
  fs::remove_all(dir);

  SafeTensors wrong_shape = good;
  TensorData& u = wrong_shape.tensors["model.layers.0.self_attn.k_proj.weight"];
  ASSERT_NE(u.shape[0], u.shape[1]);
  u.shape = {u.shape[1], u.shape[0]};  // transposed (a writer that stores [in, out])
  dir = write_hf_folder("bad_shape", cfg, wrong_shape, false);
  expect_error([&] { WorldModel::load_hf(dir); }, {"model.safetensors", "k_proj.weight", "shape"});
  fs::remove_all(dir);

  SafeTensors extra = good;
  extra.tensors["model.layers.0.self_attn.q_proj.bias"] =
      tensor_to_data(torch::zeros({48}), DType::F32);
  dir = write_hf_folder("bad_extra", cfg, extra, false);
  expect_error([&] { WorldModel::load_hf(dir); },
               {"model.safetensors", "unexpected tensor", "q_proj.bias"});
  fs::remove_all(dir);

  // Another architecture's config.json, and a folder without weights.
  nlohmann::json other = cfg;
  other["num_hidden_layers"] = 3;
  dir = write_hf_folder("bad_layers", other, good, false);
  expect_error([&] { WorldModel::load_hf(dir); }, {"missing tensor model.layers.2."});
  fs::remove_all(dir);
  dir = temp_dir("bad_empty");
  occ::write_text_atomic(dir / "config.json", cfg.dump());
  expect_error([&] { WorldModel::load_hf(dir); }, {dir.string(), "model.safetensors"});
  fs::remove_all(dir);
}

TEST(WorldModel, WeightFilesRoundTripAndRejectOtherFormats) {
  const WorldModelConfig c = tiny_world_config(true);
  WorldModel a = WorldModel::create(c, {}, 4);
  const fs::path dir = temp_dir("weights");
  a.save(dir / "wm.safetensors", {{"step", "12"}});
  WorldModel b = WorldModel::load(dir / "wm.safetensors");
  EXPECT_EQ(b.metadata().at("step"), "12");
  EXPECT_EQ(b.config().to_json(), c.to_json());
  TokenSequence s;
  s.append({1, 2, c.vocab.occ_begin});
  s.append_scene({30, 31, 32, 33, 34, 35});
  s.append(c.vocab.occ_end);
  EXPECT_EQ(a.forward_logits(s).values, b.forward_logits(s).values);  // fp32 on disk: bit-exact
  // bf16 on disk: close.
  a.save(dir / "wm-bf16.safetensors", {}, "bfloat16");
  WorldModel h = WorldModel::load(dir / "wm-bf16.safetensors");
  EXPECT_LT(max_abs_diff(to_tensor(h.forward_logits(s)), to_tensor(a.forward_logits(s))), 0.05);
  // A file of another kind, and a world model of another size, name the file.
  SafeTensors tok;
  tok.metadata["format"] = "occllama-scene-tokenizer";
  write_safetensors(dir / "tok.safetensors", tok);
  expect_error([&] { WorldModel::load(dir / "tok.safetensors"); }, {"tok.safetensors", "format"});
  SafeTensors st = read_safetensors(dir / "wm.safetensors");
  st.tensors["model.layers.0.mlp.up_proj.weight"].shape = {32, 64};
  write_safetensors(dir / "odd.safetensors", st);
  expect_error([&] { WorldModel::load(dir / "odd.safetensors"); },
               {"odd.safetensors", "up_proj", "shape"});
  fs::remove_all(dir);
}

TEST(Generation, KvCacheEqualsFullRecompute) {
  for (bool spatial : {true, false}) {
    SCOPED_TRACE(spatial ? "spatial" : "causal");
    const WorldModelConfig c = tiny_world_config(spatial);
    WorldModel model = WorldModel::create(c, {}, 11);
    TokenSequence prompt;
    prompt.append({c.vocab.bos, 3, 7, c.vocab.occ_begin});
    prompt.append_scene({30, 35, 31, 44, 40, 33});
    prompt.append({c.vocab.occ_end, c.vocab.act_begin, 47, c.vocab.act_end, c.vocab.occ_begin});
    Generation g = model.start(prompt);
    const Matrix full_prompt = model.forward_logits(prompt);
    const std::vector<float> last(full_prompt.row(full_prompt.rows - 1),
                                  full_prompt.row(full_prompt.rows - 1) + full_prompt.cols);
    ASSERT_EQ(g.last_logits().size(), last.size());
    for (size_t i = 0; i < last.size(); ++i) EXPECT_NEAR(g.last_logits()[i], last[i], 1e-5);

    // A scene by queries: the codes are the argmax of the one-shot query logits.
    Sampler greedy;
    const TokenSequence context = g.sequence();
    const std::vector<int32_t> codes = g.predict_scene(SceneGeneration::Queries, greedy);
    const Matrix q = model.scene_query_logits(context);
    ASSERT_EQ(q.rows, c.tokens_per_scene());
    ASSERT_EQ(q.cols, c.vocab_size);
    for (int i = 0; i < c.tokens_per_scene(); ++i) {
      const float* row = q.row(i) + c.vocab.scene_begin;
      EXPECT_EQ(codes[size_t(i)], int(std::max_element(row, row + c.vocab.scene_codes) - row)) << i;
    }
    // Afterwards the sequence holds the scene (no queries) and the cache equals a full pass.
    EXPECT_EQ(g.sequence().size(), context.size() + size_t(c.tokens_per_scene()));
    for (uint8_t qf : g.sequence().query) EXPECT_EQ(qf, 0);
    g.feed({c.vocab.occ_end, c.vocab.act_begin});
    // Text, token by token, against full recompute at every step.
    Sampler sampler({0.8f, 5, 0.95f, 3});
    for (int step = 0; step < 5; ++step) {
      g.generate(1, {}, sampler);
      const Matrix full = model.forward_logits(g.sequence());
      for (int64_t v = 0; v < full.cols; ++v)
        ASSERT_NEAR(g.last_logits()[size_t(v)], full.row(full.rows - 1)[v], 1e-4)
            << "step " << step;
    }
    // Token-by-token scene generation: each code is the argmax at the previous position of the
    // growing sequence; the final cache equals a full pass over the finished sequence.
    g.feed({c.vocab.act_end, c.vocab.occ_begin});
    const size_t before = g.sequence().size();
    const std::vector<int32_t> slow = g.predict_scene(SceneGeneration::Tokens, greedy);
    ASSERT_EQ(slow.size(), size_t(c.tokens_per_scene()));
    const Matrix full = model.forward_logits(g.sequence());
    for (int64_t v = 0; v < full.cols; ++v)
      ASSERT_NEAR(g.last_logits()[size_t(v)], full.row(full.rows - 1)[v], 1e-4);
    if (!spatial) {
      // Causal: the cached per-step logits are the full pass's rows.
      for (size_t i = 0; i < slow.size(); ++i) {
        const float* row = full.row(int64_t(before + i) - 1) + c.vocab.scene_begin;
        EXPECT_EQ(slow[i], int(std::max_element(row, row + c.vocab.scene_codes) - row)) << i;
      }
    }
    // truncate + clone: back to the context before the last scene, the same logits as then.
    Generation copy = g.clone();
    copy.truncate(before);
    const Matrix at = model.forward_logits(copy.sequence());
    for (int64_t v = 0; v < at.cols; ++v)
      ASSERT_NEAR(copy.last_logits()[size_t(v)], at.row(at.rows - 1)[v], 1e-4);
    EXPECT_EQ(g.sequence().size(), before + slow.size());  // the original is untouched
    expect_error([&] { g.clone().truncate(before + 2); }, {"cuts block"});
  }
}

TEST(LlamaNet, TrainingPassChunkingDoesNotChangeGradients) {
  WorldModelConfig c = tiny_world_config(true);
  const TokenSequence s = [&] {
    TokenSequence t;
    t.append({c.vocab.bos, 4, c.vocab.occ_begin});
    t.append_queries(c.vocab.query_begin, 6);
    t.append_scene({30, 31, 32, 33, 34, 35});
    t.append({c.vocab.occ_end, c.vocab.occ_begin});
    t.append_queries(c.vocab.query_begin, 6);
    t.append_scene({36, 37, 38, 39, 40, 41});
    t.append(c.vocab.occ_end);
    return t;
  }();
  std::vector<torch::Tensor> grads[2];
  double losses[2];
  for (int run = 0; run < 2; ++run) {
    c.attention_chunk = run == 0 ? 3 : 4096;
    LlamaNet net(c, torch::TensorOptions(), true, 21);
    const auto ids = make_ids({&s, &s}, torch::kCPU);
    const auto layout = make_layout({&s, &s}, torch::kCPU);
    const auto logits = net->forward(ids, layout);  // (2, T, V)
    ASSERT_EQ(logits.sizes(), torch::IntArrayRef({2, int64_t(s.size()), c.vocab_size}));
    const auto loss =
        torch::nn::functional::cross_entropy(logits.reshape({-1, c.vocab_size}), ids.reshape({-1}));
    loss.backward();
    losses[run] = loss.item<double>();
    for (const auto& p : net->parameters()) grads[run].push_back(p.grad().clone());
  }
  EXPECT_NEAR(losses[0], losses[1], 1e-6);
  for (size_t i = 0; i < grads[0].size(); ++i) {
    EXPECT_TRUE(torch::isfinite(grads[0][i]).all().item<bool>());
    EXPECT_LT(max_abs_diff(grads[0][i], grads[1][i]), 1e-5) << i;
  }
}

TEST(LlamaNet, LoraStartsAtTheBaseAndMergesExactly) {
  const WorldModelConfig c = tiny_world_config(true);
  LlamaNet net(c, torch::TensorOptions(), true, 2);
  TokenSequence s;
  s.append({1, 2, 3, c.vocab.occ_begin});
  s.append_scene({30, 31, 32, 33, 34, 35});
  const auto ids = make_ids({&s}, torch::kCPU);
  const auto layout = make_layout({&s}, torch::kCPU);
  torch::NoGradGuard no_grad;
  const auto base = net->forward(ids, layout);
  auto targets = net->linears({"q_proj", "v_proj", "down_proj"});
  ASSERT_EQ(targets.size(), size_t(3 * c.layers));
  EXPECT_EQ(targets[0].first, "model.layers.0.self_attn.q_proj");
  EXPECT_EQ(targets[2].first, "model.layers.0.mlp.down_proj");
  for (auto& [name, lin] : targets) lin->add_lora(4, 8.0f);
  EXPECT_LT(max_abs_diff(net->forward(ids, layout), base), 1e-7);  // B = 0
  EXPECT_GT(net->named_parameters().size(), 0u);
  EXPECT_TRUE(net->named_parameters().contains("model.layers.1.self_attn.v_proj.lora.a"));
  for (auto& [name, lin] : targets) lin->lora->b.normal_(0, 0.05);
  const auto adapted = net->forward(ids, layout);
  EXPECT_GT(max_abs_diff(adapted, base), 1e-3);
  for (auto& [name, lin] : targets) lin->merge_lora();
  EXPECT_FALSE(net->named_parameters().contains("model.layers.1.self_attn.v_proj.lora.a"));
  EXPECT_LT(max_abs_diff(net->forward(ids, layout), adapted), 1e-4);
  expect_error([&] { net->linears({"qkv"}); }, {"qkv"});
}

TEST(WorldModel, SceneQueriesNeedAScenePrefixAndValidInput) {
  const WorldModelConfig c = tiny_world_config(true);
  WorldModel model = WorldModel::create(c);
  Generation g = model.start();
  Sampler greedy;
  expect_error([&] { g.predict_scene(SceneGeneration::Queries, greedy); }, {"feed a context"});
  expect_error([&] { g.feed_scene({1, 2, 3}); }, {"6 tokens"});
  expect_error([&] { g.feed_scene({30, 1, 2, 3, 4, 5}); }, {"code 30"});
  TokenSequence bad;
  bad.append(c.vocab_size);
  expect_error([&] { model.forward_logits(bad); }, {"outside the vocabulary"});
  expect_error([&] { WorldModel::create(c, ModelOptions{"tpu", "float32"}); }, {"tpu"});
  expect_error([&] { WorldModel::create(c, ModelOptions{"cpu", "int8"}); }, {"int8"});
}

TEST(LlamaLogitsCommand, WritesTheNumpyReferenceLogits) {
  // `occ llama logits` as a user runs it, on a sharded bf16 checkpoint.
  const nlohmann::json cfg = tiny_hf_config();
  const fs::path probe = temp_dir("probe_cmd");
  occ::write_text_atomic(probe / "config.json", cfg.dump());
  const WorldModelConfig hf = world_model_config_from_hf(probe / "config.json");
  fs::remove_all(probe);
  const fs::path dir = write_hf_folder("cmd", cfg, random_hf_weights(hf, DType::BF16, 13), true);
  const fs::path occ_exe = fs::path(OCC_BINARY_DIR) / "bin" / "occ";
  const std::string cmd = occ_exe.string() + " llama logits --hf " + dir.string() +
                          " --tokens 1,5,9,60,0 -o " + (dir / "logits.npy").string() + " > " +
                          (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << occ::read_file(dir / "log.txt");
  const occ::NpyArray a = occ::read_npy(dir / "logits.npy");
  ASSERT_EQ(a.descr, "<f4");
  ASSERT_EQ(a.shape, (std::vector<size_t>{5, 61}));
  auto got = torch::empty({5, 61}, torch::kFloat);
  std::memcpy(got.data_ptr(), a.data.data(), a.data.size());
  TokenSequence seq;
  seq.append({1, 5, 9, 60, 0});
  const torch::Tensor ref = numpy_logits(dir, seq, false);
  EXPECT_LT(max_abs_diff(got, ref), 2e-5 * ref.abs().max().item<double>());
  // A token outside the vocabulary and a malformed list: exit status 1 and a message.
  const std::string bad = occ_exe.string() + " llama logits --hf " + dir.string() +
                          " --tokens 1,61 -o " + (dir / "x.npy").string() + " > " +
                          (dir / "err.txt").string() + " 2>&1";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_NE(occ::read_file(dir / "err.txt").find("outside the vocabulary"), std::string::npos);
  const std::string bad2 = occ_exe.string() + " llama logits --hf " + dir.string() +
                           " --tokens 1,x -o " + (dir / "x.npy").string() + " > " +
                           (dir / "err.txt").string() + " 2>&1";
  EXPECT_NE(std::system(bad2.c_str()), 0);
  EXPECT_NE(occ::read_file(dir / "err.txt").find("not a token id"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "x.npy"));
  fs::remove_all(dir);
}
