// A tiny world-model data set for tests: one scene of 14 frames driving a quarter circle,
// 2 x 2 token scenes with K = 8 codes, 16 action bins per axis, a 20-piece "text" vocabulary.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "language/actions.h"
#include "language/vocabulary.h"
#include "model/world_model_data.h"

namespace occ::model::testing {

struct TinyWorld {
  Dataset dataset;
  std::unique_ptr<WorldModelData> data;
};

inline TinyWorld tiny_world(int frames = 14, SequenceOptions options = {2, 3}) {
  TinyWorld w;
  Scene scene;
  scene.name = "scene-0000";
  TokenCache cache;
  cache.height = cache.width = 2;
  cache.codebook_size = 8;
  cache.tokenizer = "test";
  cache.tokenizer_step = "1";
  for (int f = 0; f < frames; ++f) {
    Frame fr;
    fr.token = "tok" + std::to_string(f);
    // 2 m forward per step and a gentle left turn: the step displacement rotates with the ego.
    for (int t = 0; t < 6 && f + t + 1 < frames; ++t) {
      fr.ego_future.points.push_back(Eigen::Vector2d(2.0 * (t + 1), 0.1 * (t + 1) * (t + 1)));
      fr.ego_future.valid.push_back(true);
    }
    scene.frames.push_back(fr);
    cache.scenes.push_back(scene.name);
    cache.samples.push_back(fr.token);
    for (int k = 0; k < 4; ++k) cache.codes.push_back((f + k) % 8);
  }
  w.dataset.root = "tiny";
  w.dataset.scenes.push_back(scene);
  w.dataset.splits["train"] = {scene.name};
  w.dataset.splits["val"] = {scene.name};
  std::vector<Eigen::Vector2d> offsets;
  for (int i = 0; i < 64; ++i) offsets.push_back(Eigen::Vector2d(1.5 + 0.02 * i, -0.5 + 0.02 * i));
  language::ActionBins bins = language::fit_action_bins(offsets, 16, "test");
  language::TextVocabularyInfo text;
  text.size = 20;
  text.bos = 1;
  text.eos = 2;
  text.unk = 0;
  text.fingerprint = "test";
  language::SceneVocabularyInfo si;
  si.codebook_size = 8;
  si.height = si.width = 2;
  si.tokenizer_step = "1";
  language::Vocabulary v = language::Vocabulary::create(text, si, bins);
  w.data = std::make_unique<WorldModelData>(w.dataset, cache, "cache", v, bins, options);
  return w;
}

// A one-layer decoder for the tiny world (its own vocab layout is a placeholder: the trainer and
// tiny_world_config put the data's in).
inline std::string tiny_world_config_json() {
  return R"({"name": "tiny", "dim": 32, "layers": 1, "heads": 2, "kv_heads": 1, "ffn_dim": 48,
    "scene_tokens_x": 2, "scene_tokens_y": 2, "max_positions": 512, "init_std": 0.05,
    "vocab_size": 60, "vocab": {"text_tokens": 10, "scene_begin": 10, "scene_codes": 8,
      "action_begin": 18, "action_bins": 32, "bos": 50, "eos": 51, "occ_begin": 52, "occ_end": 53,
      "act_begin": 54, "act_end": 55, "query_begin": 56}})";
}
inline WorldModelConfig tiny_world_config(const language::Vocabulary& v) {
  return with_vocabulary(WorldModelConfig::from_json(tiny_world_config_json(), "tiny"), v, "tiny");
}

}  // namespace occ::model::testing
