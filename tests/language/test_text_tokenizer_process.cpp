// The text tokenizer served by occ-text-tokenizer in a child process
// (language/text_tokenizer_process.h), what the torch commands use: it gives the in-process
// tokenizer's ids and text, and a missing, wrong or dying child is an occ::Error naming it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <functional>

#include <string>
#include <vector>

#include "language/text_tokenizer.h"
#include "language/text_tokenizer_process.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "test_util.h"

namespace occ::language {
namespace {

const char* kProgram = OCC_TEXT_TOKENIZER_PROGRAM;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class TextTokenizerProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<std::string> text;
    const char* objects[] = {"car", "truck", "bus", "pedestrian", "traffic cone", "barrier"};
    for (int i = 0; i < 200; ++i)
      text.push_back(std::string("Is there a ") + objects[i % 6] + " " + std::to_string(i % 30) +
                     " metres to the front? yes");
    TextTokenizerTrainOptions o;
    o.vocab_size = 300;
    train_text_tokenizer(text, o, model());
  }
  std::filesystem::path model() const { return dir_.path() / "text.model"; }
  test::LanguageTempDir dir_;
};

TEST_F(TextTokenizerProcessTest, EncodesAndDecodesLikeTheInProcessTokenizer) {
  const TextTokenizer local = TextTokenizer::load(model());
  const auto served = TextTokenizerProcess::start(model(), kProgram);
  const TextVocabularyInfo a = local.info(), b = served->info();
  EXPECT_EQ(a.size, b.size);
  EXPECT_EQ(a.bos, b.bos);
  EXPECT_EQ(a.eos, b.eos);
  EXPECT_EQ(a.unk, b.unk);
  EXPECT_EQ(a.pad, b.pad);
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  EXPECT_EQ(a.file, b.file);
  // Newlines, quotes, backslashes, UTF-8 and empty text survive the JSON lines.
  for (const std::string s :
       {"Is there a bus 12 metres to the front?", "two\nlines \"quoted\" \\ x", "Straße é 🚗", ""}) {
    const std::vector<int> ids = served->encode(s);
    EXPECT_EQ(ids, local.encode(s)) << s;
    EXPECT_EQ(served->decode(ids), local.decode(ids)) << s;
  }
  for (int i = 0; i < 500; ++i)
    ASSERT_EQ(served->encode("car " + std::to_string(i)).empty(), false);
  // A refused request names the model; the server goes on.
  EXPECT_NE(error_of([&] { served->decode({b.size}); }).find(model().string()), std::string::npos);
  EXPECT_EQ(served->decode(served->encode("yes")), "yes");
}

TEST_F(TextTokenizerProcessTest, AMissingWrongOrDyingChildIsAnErrorNamingIt) {
  const std::string missing = (dir_.path() / "no-such-program").string();
  const std::string e1 = error_of([&] { TextTokenizerProcess::start(model(), missing); });
  EXPECT_NE(e1.find(missing), std::string::npos) << e1;
  EXPECT_NE(e1.find("cannot run the text tokenizer"), std::string::npos) << e1;
  // A program that exits at once.
  const std::string e2 = error_of([&] { TextTokenizerProcess::start(model(), "/bin/true"); });
  EXPECT_NE(e2.find("/bin/true"), std::string::npos) << e2;
  EXPECT_NE(e2.find("exited with status 0"), std::string::npos) << e2;
  // A model the child cannot load: its message, naming the model.
  write_text_atomic(dir_.path() / "junk.model", "not a model");
  const std::string e3 =
      error_of([&] { TextTokenizerProcess::start(dir_.path() / "junk.model", kProgram); });
  EXPECT_NE(e3.find("junk.model: not a SentencePiece model"), std::string::npos) << e3;
  EXPECT_NE(error_of([&] {
              TextTokenizerProcess::start(dir_.path() / "none.model", kProgram);
            }).find("none.model"),
            std::string::npos);
  // The child dies between requests: the next request fails with the signal, no SIGPIPE.
  const auto served = TextTokenizerProcess::start(model(), kProgram);
  ASSERT_FALSE(served->encode("car").empty());
  ASSERT_EQ(::kill(served->pid(), SIGKILL), 0);
  const std::string e4 = error_of([&] { served->encode("car"); });
  EXPECT_NE(e4.find(kProgram), std::string::npos) << e4;
  EXPECT_NE(e4.find("killed by signal 9"), std::string::npos) << e4;
  // Later requests say the same (the child is reaped once, never another child of this process).
  const std::string e5 = error_of([&] { served->decode({3}); });
  EXPECT_NE(e5.find(kProgram), std::string::npos) << e5;
  EXPECT_NE(e5.find("killed by signal 9"), std::string::npos) << e5;
}

}  // namespace
}  // namespace occ::language
