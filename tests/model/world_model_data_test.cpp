// The world model's training sequences (model/world_model_data.h): layout, targets, positions,
// and the planning chain, on a hand-made scene (no torch).
#include "world_model_data_test.h"

#include <gtest/gtest.h>

#include "scenes/error.h"

namespace {
using namespace occ;
using namespace occ::model;
namespace tw = occ::model::testing;
using occ::language::Special;

TEST(WorldModelData, WorldModelExampleHasTheDocumentedLayoutAndTargets) {
  const auto w = tw::tiny_world();
  const WorldModelData& d = *w.data;
  const language::Vocabulary& v = d.vocabulary();
  const std::vector<SampleRef> samples = d.samples("train");
  ASSERT_EQ(samples.size(), 14u - 2 - 3 + 1);  // history 2 + future 3 frames in 14
  const SampleRef s = samples[2];              // current frame 3
  ASSERT_EQ(s.frame, 3);
  const TrainingExample ex = d.world_model_example(s);
  const WorldModelConfig config = tw::tiny_world_config(v);
  ex.tokens.validate(config, ex.label);
  // bos + 2 history frames (<occ> 4 </occ> <act> x y </act> = 10) + 3 future frames with 4
  // queries each (14, the last without its action: 10).
  ASSERT_EQ(ex.tokens.size(), 1u + 2 * 10 + 2 * 14 + 10);
  ASSERT_EQ(ex.target.size(), ex.tokens.size());
  EXPECT_EQ(ex.tokens.ids[0], v.bos());
  EXPECT_EQ(ex.tokens.ids[1], v.special(Special::Occ));
  // History frame 2's scene: codes (2 + k) % 8, no loss inside, <occ> predicts nothing.
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(ex.tokens.ids[size_t(2 + k)], v.scene_id((2 + k) % 8));
    EXPECT_EQ(ex.tokens.block[size_t(2 + k)], 0);
    if (k < 3) {
      EXPECT_EQ(ex.target[size_t(2 + k)], -1);
    }
  }
  EXPECT_EQ(ex.target[1], -1);
  EXPECT_EQ(ex.target[5], v.special(Special::OccEnd));  // the last scene token -> </occ>
  // </occ> -> <act> -> x -> y -> </act> -> <occ>.
  const std::vector<int32_t> a2 = d.action_ids(*s.scene, 2);
  EXPECT_EQ(ex.target[6], v.special(Special::Act));
  EXPECT_EQ(ex.target[7], a2[0]);
  EXPECT_EQ(ex.target[8], a2[1]);
  EXPECT_EQ(ex.target[9], v.special(Special::ActEnd));
  EXPECT_EQ(ex.target[10], v.special(Special::Occ));
  // The first future frame (4) starts at 21: <occ>, 4 queries at the scene's positions that
  // predict its codes over the scene range, then the scene itself.
  const size_t f = 21;
  EXPECT_EQ(ex.tokens.ids[f], v.special(Special::Occ));
  EXPECT_EQ(ex.target[f], -1);  // its next token is a query
  for (int k = 0; k < 4; ++k) {
    const size_t q = f + 1 + size_t(k), sc = f + 5 + size_t(k);
    EXPECT_EQ(ex.tokens.ids[q], v.query_id(k));
    EXPECT_TRUE(ex.tokens.query[q]);
    EXPECT_EQ(ex.tokens.positions[q], ex.tokens.positions[sc]);
    EXPECT_EQ(ex.target[q], v.scene_id((4 + k) % 8));
    EXPECT_TRUE(ex.scene_target[q]);
    EXPECT_EQ(ex.tokens.ids[sc], v.scene_id((4 + k) % 8));
    EXPECT_FALSE(ex.tokens.query[sc]);
  }
  EXPECT_EQ(ex.tokens.positions[f + 9], ex.tokens.positions[f] + 5);  // </occ> after the scene
  // The sequence ends with the last future scene's </occ>; the loss rows are 3 x 4 queries,
  // <bos> -> <occ>, the next tokens of 2 + 2 full frames (6 each: </occ>, <act>, x, y, </act>,
  // <occ>) and the last frame's </occ>.
  EXPECT_EQ(ex.tokens.ids.back(), v.special(Special::OccEnd));
  EXPECT_EQ(ex.loss_rows(), 12u + 1 + 4 * 6 + 1);
}

TEST(WorldModelData, ForecastPromptEndsWhereGenerationPlansAndCaptionsTrainOnlyTheText) {
  const auto w = tw::tiny_world();
  const WorldModelData& d = *w.data;
  const language::Vocabulary& v = d.vocabulary();
  const SampleRef s = d.samples("train")[0];
  const TokenSequence p = d.forecast_prompt(s);
  const TrainingExample ex = d.world_model_example(s);
  ASSERT_EQ(p.size(), 1u + 10 + 7);
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.ids[i], ex.tokens.ids[i]) << i;  // the prompt is the training sequence's prefix
    EXPECT_EQ(p.positions[i], ex.tokens.positions[i]) << i;
  }
  EXPECT_EQ(p.ids.back(), v.special(Special::Act));
  const TrainingExample c = d.caption_example(*s.scene, 1, {5, 6, 7});
  ASSERT_EQ(c.tokens.size(), 1u + 6 + 4);
  std::vector<int32_t> targets;
  for (int32_t t : c.target)
    if (t >= 0) targets.push_back(t);
  EXPECT_EQ(targets, (std::vector<int32_t>{5, 6, 7, v.eos()}));
  const TrainingExample plan = d.plan_example(s, {9});
  EXPECT_EQ(plan.loss_rows(), 1u + 6 + 2);  // <act>, 3 x (x, y), </act>, <eos>
  EXPECT_EQ(plan.tokens.ids[plan.tokens.size() - 2], v.special(Special::ActEnd));
}

TEST(WorldModelData, ChainsStepDisplacementsAlongTheArc) {
  // A circle of radius 10 m, 0.2 rad per step: the chord of each step in the ego frame of its
  // start is (2 R sin(a/2)) at angle a/2.
  const double R = 10, a = 0.2, c = 2 * R * std::sin(a / 2);
  std::vector<Eigen::Vector2d> steps(6, Eigen::Vector2d(c * std::cos(a / 2), c * std::sin(a / 2)));
  const auto pts = chain_step_displacements(steps);
  ASSERT_EQ(pts.size(), 6u);
  for (int t = 0; t < 6; ++t) {
    const double th = a * (t + 1);
    EXPECT_NEAR(pts[size_t(t)].x(), R * std::sin(th), 1e-9) << t;
    EXPECT_NEAR(pts[size_t(t)].y(), R * (1 - std::cos(th)), 1e-9) << t;
  }
}

TEST(WorldModelData, RejectsACacheOfAnotherTokenizerAndMissingFrames) {
  auto w = tw::tiny_world();
  TokenCache other;
  other.height = other.width = 2;
  other.codebook_size = 16;  // another codebook
  EXPECT_THROW(
      WorldModelData(w.dataset, other, "other-cache", w.data->vocabulary(), w.data->action_bins()),
      Error);
  TokenCache empty;
  empty.height = empty.width = 2;
  empty.codebook_size = 8;
  empty.tokenizer_step = "1";
  const WorldModelData d(w.dataset, empty, "empty-cache", w.data->vocabulary(),
                         w.data->action_bins(), {2, 3});
  try {
    d.world_model_example(d.samples("train")[0]);
    ADD_FAILURE() << "a frame missing from the cache was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty-cache"), std::string::npos) << e.what();
  }
}

// The shipped configs' vocabulary layouts are what language/vocabulary.h builds from their text
// tokenizer (LLaMA-2 style: bos 1, eos 2 among the text pieces; LLaMA-3: 128000 / 128009), the
// tokenizer's codebook and grid, and occ actions fit's default N bins per axis: a run with the
// default inputs keeps the config's ids, and its vocab_size is the embedding's row count.
TEST(WorldModelData, ShippedConfigsHaveTheVocabularysLayout) {
  std::vector<Eigen::Vector2d> offsets;
  for (int i = 0; i < 4000; ++i) offsets.push_back(Eigen::Vector2d(0.001 * i, -2 + 0.001 * i));
  const language::ActionBins bins =
      language::fit_action_bins(offsets, language::kDefaultActionBins, "test");
  auto vocabulary = [&](const WorldModelConfig& c, int text_size) {
    language::TextVocabularyInfo text;
    text.size = text_size;
    text.bos = c.vocab.bos;
    text.eos = c.vocab.eos;
    text.unk = 0;
    text.file = "text.model";
    language::SceneVocabularyInfo scene;
    scene.codebook_size = c.vocab.scene_codes;
    scene.height = c.scene_tokens_x;
    scene.width = c.scene_tokens_y;
    return language::Vocabulary::create(text, scene, bins);
  };
  for (const char* name : {"wm-default", "wm-paper-qa", "wm-paper"}) {
    const WorldModelConfig c = load_world_model_config(name);
    const language::Vocabulary v = vocabulary(c, c.vocab.text_tokens);
    EXPECT_NO_THROW(require_vocabulary(c, v, name)) << name;
    const WorldModelConfig derived = with_vocabulary(c, v, name);
    EXPECT_EQ(derived.vocab_size, c.vocab_size) << name;
    EXPECT_EQ(derived.to_json(), c.to_json()) << name;
    EXPECT_EQ(c.vocab.query_begin + c.tokens_per_scene(), c.vocab_size) << name;
  }
  // wm-default is the 2658-id layout (not the 2399 of a vocabulary without the chat markers and
  // with one action axis).
  const WorldModelConfig d = load_world_model_config("wm-default");
  EXPECT_EQ(d.vocab_size, 2658);
  // A text tokenizer of another size does not fit: the error names the config file, the key, the
  // text model, and says what a config for this data needs.
  const std::string file = world_model_config_file("wm-default").string();
  EXPECT_NE(file.find("wm-default.json"), std::string::npos) << file;
  try {
    require_vocabulary(d, vocabulary(d, 300), file);
    ADD_FAILURE() << "a 300-piece text vocabulary was accepted for wm-default";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find("vocab_size is 2658 in the config, 1958 for the data"), std::string::npos)
        << m;
    EXPECT_NE(m.find("text.model: 300 pieces"), std::string::npos) << m;
    EXPECT_NE(
        m.find("\"vocab_size\": 1958, \"vocab\": {\"text_tokens\": 300, \"scene_begin\": 300"),
        std::string::npos)
        << m;
  }
  // A vocabulary of another scene grid than the config's is an error naming the config.
  const auto w = tw::tiny_world();
  try {
    require_vocabulary(d, w.data->vocabulary(), "wm-default.json");
    ADD_FAILURE() << "a 2 x 2 vocabulary was accepted for 25 x 25 scenes";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wm-default.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2 x 2"), std::string::npos) << e.what();
  }
}

}  // namespace
