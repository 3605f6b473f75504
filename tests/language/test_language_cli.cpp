// The language commands as a user runs them on a generated dataset: occ qa-generate round-trips
// through occ eval --qa, occ caption --truth (and the clear error without --truth), occ actions
// fit, occ train text-tokenizer (without the torch plugin), and bad input.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "language/actions.h"
#include "language/text_tokenizer.h"
#include "language/vocabulary.h"
#include "scenes/atomic_file.h"
#include "test_util.h"

namespace occ {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::run_occ;

class LanguageCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::LanguageTempDir;
    const auto r = run_occ("generate -o " + data() +
                           " -n 3 --frames 12 --seed 1 -q --no-lidar-mask --no-camera-mask");
    ASSERT_EQ(r.status, 0) << r.out;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string data() { return (dir_->path() / "D").string(); }
  static fs::path path(const std::string& name) { return dir_->path() / name; }
  static test::LanguageTempDir* dir_;
};
test::LanguageTempDir* LanguageCli::dir_ = nullptr;

TEST_F(LanguageCli, QaGenerateRoundTripsThroughOccEvalQa) {
  ASSERT_TRUE(fs::exists(test::occ_binary()));
  const auto g = run_occ("qa-generate " + data() + " -o " + path("qa.json").string() + " --seed 2");
  ASSERT_EQ(g.status, 0) << g.out;
  EXPECT_NE(g.out.find("overall majority baseline"), std::string::npos) << g.out;
  const json q = json::parse(read_file(path("qa.json")));
  ASSERT_GT(q["questions"].size(), 50u);
  EXPECT_TRUE(q["generator"]["majority_baseline"].contains("overall"));
  // Same seed, same file.
  ASSERT_EQ(
      run_occ("qa-generate " + data() + " -o " + path("qa2.json").string() + " --seed 2 -q").status,
      0);
  EXPECT_EQ(read_file(path("qa.json")), read_file(path("qa2.json")));

  // Perfect answers score 100 %; answering "yes" everywhere scores the yes share of exist.
  json perfect = json::array(), yes = json::array();
  for (const json& x : q["questions"]) {
    perfect.push_back({{"sample_token", x["sample_token"]},
                       {"question", x["question"]},
                       {"answer", x["answer"]}});
    yes.push_back(
        {{"sample_token", x["sample_token"]}, {"question", x["question"]}, {"answer", "yes"}});
  }
  write_text_atomic(path("perfect.json"), json{{"predictions", perfect}}.dump());
  write_text_atomic(path("yes.json"), json{{"predictions", yes}}.dump());
  const auto e = run_occ("eval --qa " + path("qa.json").string() + " --qa-answers " +
                         path("perfect.json").string() + " -o " + path("eval").string());
  ASSERT_EQ(e.status, 0) << e.out;
  EXPECT_NE(e.out.find("100.0"), std::string::npos) << e.out;
  const auto y = run_occ("eval --qa " + path("qa.json").string() + " --qa-answers " +
                         path("yes.json").string() + " -o " + path("eval-yes").string());
  ASSERT_EQ(y.status, 0) << y.out;
  EXPECT_NE(y.out.find("50.0"), std::string::npos) << y.out;  // exist is balanced yes/no
}

TEST_F(LanguageCli, QaGenerateErrorsNameTheFile) {
  const auto r =
      run_occ("qa-generate " + data() + " --split test -o " + path("never.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("occ_infos.json"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(path("never.json")));
  write_text_atomic(path("bad_qa.json"), "{\"questions\": [{\"sample_token\": 1}]}");
  write_text_atomic(path("no_answers.json"), "[]");
  const auto e = run_occ("eval --qa " + path("bad_qa.json").string() + " --qa-answers " +
                         path("no_answers.json").string());
  EXPECT_EQ(e.status, 1);
  EXPECT_NE(e.out.find("bad_qa.json question 0"), std::string::npos) << e.out;
}

TEST_F(LanguageCli, CaptionTruthAndWithoutTruth) {
  const auto c =
      run_occ("caption " + data() + " --truth -o " + path("captions.jsonl").string() + " --seed 4");
  ASSERT_EQ(c.status, 0) << c.out;
  EXPECT_NE(c.out.find("Wrote 36 captions"), std::string::npos) << c.out;
  const std::string text = read_file(path("captions.jsonl"));
  size_t lines = 0;
  for (char ch : text) lines += ch == '\n';
  EXPECT_EQ(lines, 36u);
  const json first = json::parse(text.substr(0, text.find('\n')));
  EXPECT_TRUE(first.contains("caption"));
  EXPECT_NE(first["caption"].get<std::string>().find(" m"), std::string::npos) << first;
  ASSERT_EQ(
      run_occ("caption " + data() + " --truth -q -o " + path("c2.jsonl").string() + " --seed 4")
          .status,
      0);
  EXPECT_EQ(read_file(path("c2.jsonl")), text);

  const auto w = run_occ("caption " + data() + " -o " + path("wm.jsonl").string());
  EXPECT_EQ(w.status, 1);
  EXPECT_NE(w.out.find("world model"), std::string::npos) << w.out;
  EXPECT_NE(w.out.find("--truth"), std::string::npos) << w.out;
  EXPECT_FALSE(fs::exists(path("wm.jsonl")));
}

TEST_F(LanguageCli, ActionsFitWritesBinsAndReportsTheRoundTrip) {
  const auto a =
      run_occ("actions fit " + data() + " -o " + path("actions.json").string() + " --bins 64");
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_NE(a.out.find("64 per axis"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("mean"), std::string::npos) << a.out;
  const language::ActionBins b = language::read_action_bins(path("actions.json"));
  EXPECT_EQ(b.bins_per_axis(), 64);
  EXPECT_EQ(b.split, "train");
  const auto bad =
      run_occ("actions fit " + data() + " -o " + path("a1.json").string() + " --bins 1");
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.out.find("--bins"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(path("a1.json")));
}

TEST_F(LanguageCli, TrainTextTokenizerWithoutThePlugin) {
  ASSERT_EQ(run_occ("caption " + data() + " --truth -q -o " + path("cap.jsonl").string()).status,
            0);
  ASSERT_EQ(run_occ("qa-generate " + data() + " -q -o " + path("q.json").string()).status, 0);
  // A plugin path that does not exist: text-tokenizer must not need it.
  const std::string env = "OCC_MODEL_COMMANDS=" + path("no-plugin.so").string() + " ";
  const std::string cmd = env + test::occ_binary().string() + " train text-tokenizer --captions " +
                          path("cap.jsonl").string() + " --questions " + path("q.json").string() +
                          " -o " + path("text.model").string() + " --vocab-size 400 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << out;
  EXPECT_NE(out.find("400 pieces"), std::string::npos) << out;
  EXPECT_NE(out.find("settings as LLaMA-2's tokenizer.model"), std::string::npos) << out;
  const language::TextTokenizer tok = language::TextTokenizer::load(path("text.model"));
  EXPECT_EQ(tok.size(), 400);
  const auto ids = tok.encode("How many parked cars are there to the front left of me?");
  EXPECT_EQ(tok.decode(ids), "How many parked cars are there to the front left of me?");
  EXPECT_LT(ids.size(), 20u);  // the question text is learnt, not spelt out

  const auto help = run_occ("train text-tokenizer --help");
  EXPECT_EQ(help.status, 0) << help.out;
  EXPECT_NE(help.out.find("--vocab-size"), std::string::npos) << help.out;
  // Another model type is reported as differing from LLaMA-2's settings.
  const auto uni =
      run_occ("train text-tokenizer -c " + path("cap.jsonl").string() +
              " --model-type unigram --vocab-size 400 -o " + path("uni.model").string());
  EXPECT_EQ(uni.status, 0) << uni.out;
  EXPECT_NE(uni.out.find("differs from LLaMA-2's settings: model_type: unigram (LLaMA-2: bpe)"),
            std::string::npos)
      << uni.out;
  const auto none = run_occ("train text-tokenizer -o " + path("x.model").string());
  EXPECT_EQ(none.status, 1);
  EXPECT_NE(none.out.find("--captions"), std::string::npos) << none.out;
  write_text_atomic(path("junk.jsonl"), "not json\n");
  const auto junk = run_occ("train text-tokenizer -c " + path("junk.jsonl").string() + " -o " +
                            path("x.model").string());
  EXPECT_EQ(junk.status, 1);
  EXPECT_NE(junk.out.find("junk.jsonl line 1"), std::string::npos) << junk.out;
  EXPECT_FALSE(fs::exists(path("x.model")));
}

}  // namespace
}  // namespace occ
