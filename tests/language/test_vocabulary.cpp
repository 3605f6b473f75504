// The unified vocabulary: layout, JSON / safetensors-metadata round trips, and the rejection of
// mismatching tokenizers, token caches and action files.
#include <random>

#include <gtest/gtest.h>

#include "language/text_tokenizer.h"
#include "language/vocabulary.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "test_util.h"

namespace occ::language {
namespace {

ActionBins bins(int n, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> fwd(0.0, 7.0), lat(-0.6, 0.6);
  std::vector<Eigen::Vector2d> v;
  for (int i = 0; i < 500; ++i) v.emplace_back(fwd(rng), lat(rng));
  return fit_action_bins(v, n, "test");
}

TextVocabularyInfo llama_like_text(int size = 32000) {
  TextVocabularyInfo t;
  t.size = size;
  t.unk = 0;
  t.bos = 1;
  t.eos = 2;
  t.file = "tokenizer.model";
  t.fingerprint = "0123456789abcdef";
  return t;
}

SceneVocabularyInfo scene(int k = 2048, int h = 25, int w = 25) {
  SceneVocabularyInfo s;
  s.codebook_size = k;
  s.height = h;
  s.width = w;
  s.tokenizer_step = "42000";
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Vocabulary, LaysOutTextSceneActionSpecialsInOneIdSpace) {
  const Vocabulary v = Vocabulary::create(llama_like_text(), scene(), bins(128));
  EXPECT_EQ(v.text_size(), 32000);
  EXPECT_EQ(v.scene_begin(), 32000);
  EXPECT_EQ(v.scene_id(0), 32000);
  EXPECT_EQ(v.scene_id(2047), 34047);
  EXPECT_EQ(v.scene_code(34047), 2047);
  EXPECT_EQ(v.action_begin(), 34048);
  EXPECT_EQ(v.action_size(), 256);
  EXPECT_EQ(v.special_begin(), 34048 + 256);
  EXPECT_EQ(v.num_queries(), 625);
  // 9 fixed specials (the text tokenizer has BOS/EOS), then 625 queries.
  EXPECT_EQ(v.size(), 34048 + 256 + 9 + 625);
  EXPECT_EQ(v.bos(), 1);
  EXPECT_EQ(v.eos(), 2);
  EXPECT_EQ(v.token_name(v.special(Special::Occ)), "<occ>");
  EXPECT_EQ(v.token_name(v.special(Special::OccEnd)), "</occ>");
  EXPECT_EQ(v.token_name(v.special(Special::Act)), "<act>");
  EXPECT_EQ(v.token_name(v.special(Special::ActEnd)), "</act>");
  EXPECT_EQ(v.token_name(v.special(Special::User)), "<user>");
  EXPECT_EQ(v.token_name(v.special(Special::Assistant)), "<assistant>");
  EXPECT_EQ(v.token_name(v.special(Special::EndOfTurn)), "<eot>");
  EXPECT_EQ(v.token_name(v.query_id(0)), "<que_0>");
  EXPECT_EQ(v.token_name(v.query_id(624)), "<que_624>");
  EXPECT_EQ(v.query_id(624), v.size() - 1);
  EXPECT_EQ(v.token_name(v.action_id(0)), "<act_x_0>");
  EXPECT_EQ(v.token_name(v.action_id(128)), "<act_y_0>");
  EXPECT_EQ(v.action_local(v.action_id(200)), 200);
  EXPECT_EQ(v.kind(5), TokenKind::Text);
  EXPECT_EQ(v.kind(32000), TokenKind::Scene);
  EXPECT_EQ(v.kind(34048), TokenKind::Action);
  EXPECT_EQ(v.kind(v.size() - 1), TokenKind::Special);
  EXPECT_THROW(v.kind(v.size()), Error);
  EXPECT_THROW(v.scene_id(2048), Error);
  EXPECT_THROW(v.scene_code(5), Error);
  EXPECT_THROW(v.action_id(256), Error);
  EXPECT_THROW(v.query_id(625), Error);
  // Every id has a distinct name.
  std::set<std::string> names;
  for (int id = 0; id < v.size(); ++id) names.insert(v.token_name(id));
  EXPECT_EQ(int(names.size()), v.size());

  const auto s = v.wrap_scene({0, 7, 2047});
  EXPECT_EQ(s, (std::vector<int>{v.special(Special::Occ), 32000, 32007, 34047,
                                 v.special(Special::OccEnd)}));
  const auto a = v.wrap_actions({3, 131});
  EXPECT_EQ(a,
            (std::vector<int>{v.special(Special::Act), 34051, 34179, v.special(Special::ActEnd)}));
  EXPECT_THROW(v.wrap_scene({2048}), Error);
}

TEST(Vocabulary, TextWithoutBosEosGetsSpecials) {
  TextVocabularyInfo t = llama_like_text(100);
  t.bos = t.eos = -1;
  const Vocabulary v = Vocabulary::create(t, scene(16, 2, 2), bins(4));
  EXPECT_EQ(v.token_name(v.bos()), "<bos>");
  EXPECT_EQ(v.token_name(v.eos()), "<eos>");
  EXPECT_EQ(v.size(), 100 + 16 + 8 + 11 + 4);
}

TEST(Vocabulary, RejectsEmptyOrInconsistentInputs) {
  EXPECT_THROW(Vocabulary::create(llama_like_text(0), scene(), bins(8)), Error);
  EXPECT_THROW(Vocabulary::create(llama_like_text(), scene(0), bins(8)), Error);
  EXPECT_THROW(Vocabulary::create(llama_like_text(), scene(8, 0, 4), bins(8)), Error);
  TextVocabularyInfo t = llama_like_text(10);
  t.eos = 10;
  EXPECT_THROW(Vocabulary::create(t, scene(), bins(8)), Error);
}

TEST(Vocabulary, JsonFileAndMetadataRoundTrip) {
  test::LanguageTempDir dir;
  const Vocabulary v = Vocabulary::create(llama_like_text(), scene(512, 25, 25), bins(64));
  const Vocabulary j = Vocabulary::from_json(v.to_json(), "mem");
  EXPECT_EQ(j, v);
  EXPECT_EQ(j.size(), v.size());
  v.write(dir.path() / "vocab.json");
  EXPECT_EQ(Vocabulary::read(dir.path() / "vocab.json"), v);
  std::map<std::string, std::string> meta{{"step", "10"}};
  v.store_in(meta);
  EXPECT_EQ(Vocabulary::from_metadata(meta, "wm.safetensors"), v);
  meta.erase(Vocabulary::kMetadataKey);
  EXPECT_NE(error_of([&] {
              Vocabulary::from_metadata(meta, "wm.safetensors");
            }).find("wm.safetensors: has no occ_vocabulary"),
            std::string::npos);
}

TEST(Vocabulary, RejectsEditedOrMalformedFilesNamingThem) {
  test::LanguageTempDir dir;
  const Vocabulary v = Vocabulary::create(llama_like_text(), scene(), bins(32));
  const auto path = dir.path() / "vocab.json";
  std::string text = v.to_json();
  // Shift the action range: the layout no longer follows from the sizes.
  const std::string key = "\"begin\":" + std::to_string(v.action_begin());
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"begin\":" + std::to_string(v.action_begin() + 1));
  write_text_atomic(path, text);
  const std::string e = error_of([&] { Vocabulary::read(path); });
  EXPECT_NE(e.find(path.string()), std::string::npos) << e;
  EXPECT_NE(e.find("inconsistent"), std::string::npos) << e;
  write_text_atomic(path, "{\"format\": \"occllama-vocabulary\", \"format_version\": 1}");
  EXPECT_NE(error_of([&] { Vocabulary::read(path); }).find("malformed vocabulary"),
            std::string::npos);
  write_text_atomic(path, "[1, 2");
  EXPECT_NE(error_of([&] { Vocabulary::read(path); }).find("not valid JSON"), std::string::npos);
}

TEST(Vocabulary, RejectsMismatchingSceneTokensAndActionFiles) {
  test::LanguageTempDir dir;
  const ActionBins a = bins(32);
  const Vocabulary v = Vocabulary::create(llama_like_text(), scene(2048, 25, 25), a);
  EXPECT_NO_THROW(v.check_scene(scene(2048, 25, 25), "cache/tokens.json"));
  EXPECT_NE(error_of([&] {
              v.check_scene(scene(512, 25, 25), "cache/tokens.json");
            }).find("cache/tokens.json: scene codebook has 512 codes"),
            std::string::npos);
  EXPECT_NE(
      error_of([&] { v.check_scene(scene(2048, 50, 50), "cache/tokens.json"); }).find("50 x 50"),
      std::string::npos);
  SceneVocabularyInfo other_step = scene();
  other_step.tokenizer_step = "100";
  EXPECT_THROW(v.check_scene(other_step, "cache/tokens.json"), Error);
  other_step.tokenizer_step = "";  // unknown: not checked
  EXPECT_NO_THROW(v.check_scene(other_step, "cache/tokens.json"));

  write_action_bins(dir.path() / "same.json", a);
  EXPECT_NO_THROW(v.check_action_file(dir.path() / "same.json"));
  write_action_bins(dir.path() / "other.json", bins(32, 2));
  EXPECT_NE(error_of([&] {
              v.check_action_file(dir.path() / "other.json");
            }).find((dir.path() / "other.json").string() + ": action bins differ"),
            std::string::npos);
  write_action_bins(dir.path() / "fewer.json", bins(16));
  EXPECT_NE(
      error_of([&] { v.check_action_file(dir.path() / "fewer.json"); }).find("16 action bins"),
      std::string::npos);
}

TEST(TextTokenizer, TrainsLoadsEncodesAndIsCheckedByTheVocabulary) {
  test::LanguageTempDir dir;
  std::vector<std::string> text;
  const char* objects[] = {"car", "truck", "bus", "pedestrian", "traffic cone", "barrier"};
  const char* places[] = {"front", "back", "front left", "front right", "back left", "back right"};
  for (int i = 0; i < 300; ++i)
    text.push_back(std::string("There is a ") + objects[i % 6] + " to the " + places[(i / 6) % 6] +
                   " of me, " + std::to_string(i % 40) + " metres away.");
  TextTokenizerTrainOptions o;
  o.vocab_size = 400;
  train_text_tokenizer(text, o, dir.path() / "text.model");
  const TextTokenizer tok = TextTokenizer::load(dir.path() / "text.model");
  EXPECT_EQ(tok.size(), 400);
  EXPECT_EQ(tok.unk(), 0);
  EXPECT_EQ(tok.bos(), 1);
  EXPECT_EQ(tok.eos(), 2);
  const std::vector<int> ids = tok.encode("There is a bus to the back left of me.");
  EXPECT_FALSE(ids.empty());
  EXPECT_EQ(tok.decode(ids), "There is a bus to the back left of me.");
  EXPECT_THROW(tok.decode({400}), Error);
  EXPECT_EQ(tok.fingerprint().size(), 16u);

  const Vocabulary v = Vocabulary::create(tok.info(), scene(64, 4, 4), bins(8));
  EXPECT_EQ(v.text_info().file, "text.model");
  EXPECT_NO_THROW(v.check_text_tokenizer_file(dir.path() / "text.model"));
  o.vocab_size = 420;
  train_text_tokenizer(text, o, dir.path() / "bigger.model");
  EXPECT_NE(error_of([&] {
              v.check_text_tokenizer_file(dir.path() / "bigger.model");
            }).find((dir.path() / "bigger.model").string() + ": text tokenizer has 420 pieces"),
            std::string::npos);
  // Same size, different text: the fingerprint tells them apart.
  std::vector<std::string> other = text;
  for (auto& s : other) s += " Moving quickly.";
  o.vocab_size = 400;
  train_text_tokenizer(other, o, dir.path() / "other.model");
  EXPECT_NE(error_of([&] {
              v.check_text_tokenizer_file(dir.path() / "other.model");
            }).find("fingerprint"),
            std::string::npos);

  write_text_atomic(dir.path() / "junk.model", "not a model");
  EXPECT_NE(error_of([&] {
              TextTokenizer::load(dir.path() / "junk.model");
            }).find((dir.path() / "junk.model").string() + ": not a SentencePiece model"),
            std::string::npos);
  EXPECT_THROW(TextTokenizer::load(dir.path() / "missing.model"), Error);
  // Too large a vocabulary for the text: an error, and nothing written.
  o.vocab_size = 100000;
  EXPECT_THROW(train_text_tokenizer(text, o, dir.path() / "huge.model"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "huge.model"));
}

}  // namespace
}  // namespace occ::language
