// LLaMA-2's tokenizer.model cannot be downloaded here, so the strongest check available: train a
// 32000-piece SentencePiece model with LLaMA-2's trainer and normaliser settings (through
// train_text_tokenizer, what occ-text-tokenizer runs), load it through TextTokenizer::load (the
// loader used for LLaMA-2's file), and check what LLaMA-2's file is known to do: the settings the
// file records, <unk> <s> </s> at 0 1 2 and the 256 byte pieces at 3..258 (LLaMA-2: <0x0A> = 13,
// <0xF0> = 243), byte fallback for characters outside the vocabulary, digits split, the dummy
// prefix, identity normalisation, whitespace kept, every piece round-tripping, and the unified
// vocabulary laid out after the 32000 text ids as the HF LLaMA-2 model's embedding needs.
// When a real LLaMA-2 tokenizer.model is given (OCC_LLAMA2_TOKENIZER), the last test checks it
// against ids it is known to produce; without one it skips and says so (docs/LANGUAGE.md).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "language/actions.h"
#include "language/instructions.h"
#include "language/text_tokenizer.h"
#include "language/vocabulary.h"
#include "scenes/error.h"
#include "test_util.h"

namespace occ::language {
namespace {

namespace fs = std::filesystem;
constexpr int kLlamaPieces = 32000;
const std::string kSpace = "\xe2\x96\x81";         // U+2581, SentencePiece's whitespace mark
const std::string kThumbsUp = "\xf0\x9f\x91\x8d";  // U+1F44D, 4 UTF-8 bytes

// A corpus large and varied enough for 32000 BPE pieces: the instruction templates, driving
// sentences, and pseudo-words drawn Zipf-like from a 40k-word lexicon (so that merges do not run
// out), with digits and punctuation. ASCII only: everything else must go through byte fallback.
std::vector<std::string> corpus() {
  std::vector<std::string> text = all_instruction_texts();
  std::mt19937 rng(11);
  const std::string onsets[] = {"b",  "c",  "d",  "f",  "g",  "h",  "j", "k", "l",
                                "m",  "n",  "p",  "r",  "s",  "t",  "v", "w", "z",
                                "br", "st", "tr", "pl", "ch", "sh", "gr"};
  const std::string vowels[] = {"a", "e", "i", "o", "u", "ai", "ou", "ea"};
  const std::string codas[] = {"", "", "", "n", "r", "s", "t", "l", "nd", "ck"};
  auto pick = [&rng](const auto& arr) {
    return arr[std::uniform_int_distribution<size_t>(0, std::size(arr) - 1)(rng)];
  };
  std::vector<std::string> lexicon;
  std::set<std::string> seen;
  while (lexicon.size() < 40000) {
    std::string w;
    const int syllables = std::uniform_int_distribution<int>(1, 4)(rng);
    for (int s = 0; s < syllables; ++s) w += pick(onsets) + pick(vowels) + pick(codas);
    if (seen.insert(w).second) lexicon.push_back(w);
  }
  const char* objects[] = {"car", "truck", "bus", "pedestrian", "traffic cone", "barrier"};
  const char* places[] = {"front", "back", "front left", "front right", "back left", "back right"};
  for (int i = 0; i < 2000; ++i)
    text.push_back(std::string("There is a ") + objects[i % 6] + " to the " + places[(i / 6) % 6] +
                   " of me, " + std::to_string(i % 97) + " metres away.");
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < 60000; ++s) {
    std::string line;
    const int words = std::uniform_int_distribution<int>(6, 14)(rng);
    for (int k = 0; k < words; ++k) {
      // Zipf-like: index ~ n^u, most words rare, a few frequent.
      const size_t idx = size_t(std::pow(double(lexicon.size()), u(rng))) - 1;
      std::string w = lexicon[std::min(idx, lexicon.size() - 1)];
      if (k == 0) w[0] = char(std::toupper(w[0]));
      line += (k ? " " : "") + w;
      if (u(rng) < 0.05) line += " " + std::to_string(int(u(rng) * 2000));
      if (u(rng) < 0.08) line += ",";
    }
    text.push_back(line + (u(rng) < 0.8 ? "." : "?"));
  }
  return text;
}

class Llama2Tokenizer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::LanguageTempDir;
    TextTokenizerTrainOptions o;
    o.vocab_size = kLlamaPieces;
    o.character_coverage = llama2_tokenizer_settings().character_coverage;
    train_text_tokenizer(corpus(), o, model_path());
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path model_path() { return dir_->path() / "llama2-like.model"; }
  static test::LanguageTempDir* dir_;
};
test::LanguageTempDir* Llama2Tokenizer::dir_ = nullptr;

TEST_F(Llama2Tokenizer, FileRecordsLlama2TrainerAndNormaliserSettings) {
  const TextTokenizer tok = TextTokenizer::load(model_path());
  const TextTokenizerSettings& s = tok.settings();
  const std::vector<std::string> diff = differences_from_llama2(s, /*with_size=*/true);
  EXPECT_TRUE(diff.empty()) << ::testing::PrintToString(diff);
  EXPECT_EQ(s.model_type, "bpe");
  EXPECT_EQ(s.vocab_size, kLlamaPieces);
  EXPECT_TRUE(s.byte_fallback);
  EXPECT_TRUE(s.split_digits);
  EXPECT_EQ(s.normalizer, "identity");
  EXPECT_TRUE(s.add_dummy_prefix);
  EXPECT_FALSE(s.remove_extra_whitespaces);
  // The comparison itself can fail: a model with SentencePiece's defaults differs.
  TextTokenizerSettings defaults;
  EXPECT_GE(differences_from_llama2(defaults).size(), 5u);
}

TEST_F(Llama2Tokenizer, IdLayoutAndBytePiecesAsLlama2) {
  const TextTokenizer tok = TextTokenizer::load(model_path());
  ASSERT_EQ(tok.size(), kLlamaPieces);
  EXPECT_EQ(tok.unk(), 0);
  EXPECT_EQ(tok.bos(), 1);
  EXPECT_EQ(tok.eos(), 2);
  EXPECT_EQ(tok.pad(), -1);
  EXPECT_EQ(tok.piece(0), "<unk>");
  EXPECT_EQ(tok.piece(1), "<s>");
  EXPECT_EQ(tok.piece(2), "</s>");
  // Byte b is id 3 + b, as in LLaMA-2 (<0x0A> = 13, <0xF0> = 243, <0xFF> = 258).
  for (int b = 0; b < 256; ++b) {
    char name[8];
    std::snprintf(name, sizeof name, "<0x%02X>", b);
    EXPECT_EQ(tok.piece(3 + b), name);
    EXPECT_TRUE(tok.is_byte(3 + b)) << b;
  }
  EXPECT_EQ(tok.piece_id("<0x0A>"), 13);
  EXPECT_EQ(tok.piece_id("<0xF0>"), 243);
  EXPECT_FALSE(tok.is_byte(259));
  EXPECT_FALSE(tok.is_byte(0));
  // Every piece maps back to its id: no duplicates, nothing lost in the file.
  for (int id = 0; id < tok.size(); ++id) ASSERT_EQ(tok.piece_id(tok.piece(id)), id) << id;
  EXPECT_EQ(tok.piece_id("no such piece"), tok.unk());
}

TEST_F(Llama2Tokenizer, ByteFallbackDigitsPrefixNormalisationWhitespace) {
  const TextTokenizer tok = TextTokenizer::load(model_path());
  auto pieces = [&tok](const std::string& text) {
    std::vector<std::string> out;
    for (int id : tok.encode(text)) out.push_back(tok.piece(id));
    return out;
  };
  // Byte fallback: an emoji becomes "▁" and its four UTF-8 bytes, as LLaMA-2 encodes
  // "This is 👍, an emoji." (ids 29871, 243, 162, 148, 144 there); never <unk>.
  const std::string emoji = "This is " + kThumbsUp + ", an emoji.";
  const std::vector<int> ids = tok.encode(emoji);
  const std::vector<int> bytes = {243, 162, 148, 144};
  auto at = std::search(ids.begin(), ids.end(), bytes.begin(), bytes.end());
  ASSERT_NE(at, ids.end()) << ::testing::PrintToString(pieces(emoji));
  ASSERT_NE(at, ids.begin());
  EXPECT_EQ(tok.piece(*(at - 1)), kSpace);
  EXPECT_EQ(std::count(ids.begin(), ids.end(), tok.unk()), 0);
  EXPECT_EQ(tok.decode(ids), emoji);
  // Characters outside the vocabulary in several scripts, and control bytes.
  for (const std::string& text :
       {std::string("caf\xc3\xa9 \xe6\x97\xa5\xe6\x9c\xac"), std::string("line one\nline two\ttab"),
        std::string("\xd0\x9f\xd1\x80\xd0\xb8\xd0\xb2\xd0\xb5\xd1\x82")}) {
    const std::vector<int> t = tok.encode(text);
    EXPECT_EQ(std::count(t.begin(), t.end(), tok.unk()), 0) << text;
    EXPECT_EQ(tok.decode(t), text);
  }
  const std::vector<int> nl = tok.encode("a\nb");
  EXPECT_NE(std::find(nl.begin(), nl.end(), 13), nl.end());  // <0x0A>, LLaMA-2's newline id

  // Digits one by one.
  std::vector<std::string> digits;
  for (const std::string& p : pieces("2026 12345"))
    if (p.find_first_of("0123456789") != std::string::npos) digits.push_back(p);
  EXPECT_EQ(digits.size(), 9u) << ::testing::PrintToString(pieces("2026 12345"));
  for (const std::string& d : digits) EXPECT_LE(d.size(), kSpace.size() + 1) << d;

  // The dummy prefix: the first piece starts with "▁" although the text starts with a letter.
  EXPECT_EQ(pieces("There is a car.").front().rfind(kSpace, 0), 0u);

  // Identity normalisation: full-width letters and the "fi" ligature stay themselves (NFKC would
  // fold them to ASCII "full" and "fi").
  const std::string fullwidth = "\xef\xbd\x86\xef\xbd\x95\xef\xbd\x8c\xef\xbd\x8c";  // ｆｕｌｌ
  const std::vector<int> fw = tok.encode(fullwidth);
  EXPECT_EQ(tok.decode(fw), fullwidth);
  EXPECT_NE(fw, tok.encode("full"));
  const std::string ligature = "\xef\xac\x81sh";  // ﬁsh
  EXPECT_EQ(tok.decode(tok.encode(ligature)), ligature);

  // Whitespace is kept as it is: runs of spaces and leading spaces round-trip.
  for (const std::string text : {"a  b   c", "  two leading", "trailing  ", "tab\tand  more"})
    EXPECT_EQ(tok.decode(tok.encode(text)), text) << "'" << text << "'";

  // Round trip over the training text and the instruction templates.
  for (const std::string& s : all_instruction_texts()) EXPECT_EQ(tok.decode(tok.encode(s)), s);
  // BOS / EOS are control pieces: decoding drops them.
  std::vector<int> framed = tok.encode("How many cars are there?");
  framed.insert(framed.begin(), tok.bos());
  framed.push_back(tok.eos());
  EXPECT_EQ(tok.decode(framed), "How many cars are there?");
}

TEST_F(Llama2Tokenizer, VocabularyLaysOutTheLlama2TextIdsFirst) {
  const TextTokenizer tok = TextTokenizer::load(model_path());
  ActionBins bins;
  {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> fwd(0.0, 7.0), lat(-0.6, 0.6);
    std::vector<Eigen::Vector2d> v;
    for (int i = 0; i < 2000; ++i) v.emplace_back(fwd(rng), lat(rng));
    bins = fit_action_bins(v, 256, "test");
  }
  SceneVocabularyInfo scene;
  scene.codebook_size = 2048;
  scene.height = scene.width = 25;
  const Vocabulary v = Vocabulary::create(tok.info(), scene, bins);
  // HF LLaMA-2 (config vocab_size 32000): embedding rows 0..31999 keep their ids; scene codes,
  // actions and specials are new rows appended after them (resize_token_embeddings(v.size())).
  EXPECT_EQ(v.text_size(), 32000);
  EXPECT_EQ(v.bos(), 1);
  EXPECT_EQ(v.eos(), 2);
  EXPECT_EQ(v.scene_begin(), 32000);
  EXPECT_EQ(v.scene_id(2047), 34047);
  EXPECT_EQ(v.action_begin(), 34048);
  EXPECT_EQ(v.action_size(), 512);
  EXPECT_EQ(v.special_begin(), 34560);
  EXPECT_EQ(v.num_queries(), 625);
  // The text model has BOS/EOS, so no <bos>/<eos> specials: 9 fixed specials, 625 queries.
  EXPECT_EQ(v.size(), 34560 + 9 + 625);
  for (int id = v.special_begin(); id < v.size(); ++id) {
    EXPECT_NE(v.token_name(id), "<bos>");
    EXPECT_NE(v.token_name(id), "<eos>");
  }
  for (int id : tok.encode("What status is the bus to the front left of me?"))
    EXPECT_EQ(v.kind(id), TokenKind::Text);
  EXPECT_NO_THROW(v.check_text_tokenizer_file(model_path()));
  EXPECT_EQ(v.text_info().fingerprint, tok.fingerprint());
}

// A real LLaMA-2 tokenizer.model, when one is given: the same loader, and ids the released file
// is known to produce (dotnet/machinelearning's LlamaTests on hf-internal-testing/llama-tokenizer,
// LLaMA-1/2's shared vocabulary).
// Compiled only when CMake is configured with -DOCC_LLAMA2_TOKENIZER=PATH (the file is not
// available offline; docs/LANGUAGE.md); then a missing or wrong file fails, it never skips.
#ifdef OCC_LLAMA2_TOKENIZER_PATH
TEST(Llama2TokenizerFile, RealFileWhenGiven) {
  const char* path = OCC_LLAMA2_TOKENIZER_PATH;
  const TextTokenizer tok = TextTokenizer::load(path);
  EXPECT_TRUE(differences_from_llama2(tok.settings(), true).empty())
      << ::testing::PrintToString(differences_from_llama2(tok.settings(), true));
  EXPECT_EQ(tok.size(), 32000);
  EXPECT_EQ(tok.encode("Hello, world!"), (std::vector<int>{15043, 29892, 3186, 29991}));
  EXPECT_EQ(
      tok.encode("This is " + kThumbsUp + ", an emoji."),
      (std::vector<int>{910, 338, 29871, 243, 162, 148, 144, 29892, 385, 953, 29877, 2397, 29889}));
  EXPECT_EQ(tok.piece(29871), kSpace);
  EXPECT_EQ(tok.piece_id("<0x0A>"), 13);
}
#endif  // OCC_LLAMA2_TOKENIZER_PATH

}  // namespace
}  // namespace occ::language
