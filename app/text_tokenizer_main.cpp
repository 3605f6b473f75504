// occ-text-tokenizer, what `occ train text-tokenizer` runs: a SentencePiece BPE model on the
// caption, question and instruction text. `occ train` goes to the torch plugin, but this stage
// needs no torch, and SentencePiece's protobuf-lite cannot share a process with libtorch's
// protobuf (language/CMakeLists.txt): the launcher (model_commands_launcher.cpp) executes this
// program, next to `occ`, with the arguments after `text-tokenizer`.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "analysis/qa_metrics.h"
#include "app/run_cli.h"
#include "language/captions.h"
#include "language/instructions.h"
#include "language/text_tokenizer.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct TextTokenizerArgs {
  std::vector<std::string> captions, questions;
  std::string out;
  language::TextTokenizerTrainOptions options;
};

void train(const TextTokenizerArgs& a) {
  if (a.captions.empty() && a.questions.empty())
    throw Error("occ train text-tokenizer", "give --captions and/or --questions");
  std::vector<std::string> text = language::all_instruction_texts();
  size_t captions = 0, questions = 0;
  for (const std::string& c : a.captions) {
    for (std::string& s : language::read_caption_texts(c)) text.push_back(std::move(s));
    captions = text.size();
  }
  captions -= std::min(captions, language::all_instruction_texts().size());
  for (const std::string& q : a.questions) {
    const auto qs = read_qa_questions(q);
    if (qs.empty()) throw Error(q, "holds no questions");
    for (const QaQuestion& x : qs) {
      text.push_back(x.question);
      text.push_back(x.answer);
    }
    questions += qs.size();
  }
  language::train_text_tokenizer(text, a.options, a.out);
  const language::TextTokenizer tok = language::TextTokenizer::load(a.out);
  std::printf("Trained %s on %zu captions, %zu questions and %zu instruction templates\n",
              a.options.model_type.c_str(), captions, questions,
              language::all_instruction_texts().size());
  std::printf("  %d pieces (unk %d, bos %d, eos %d), fingerprint %s\n", tok.size(), tok.unk(),
              tok.bos(), tok.eos(), tok.fingerprint().c_str());
  // What the model file records, against LLaMA-2's tokenizer.model (the size aside).
  const std::vector<std::string> diff = language::differences_from_llama2(tok.settings());
  if (diff.empty()) {
    std::printf(
        "  trainer and normaliser settings as LLaMA-2's tokenizer.model (BPE, byte "
        "fallback, digits split, identity normalisation)\n");
  } else {
    std::string list;
    for (const std::string& d : diff) list += (list.empty() ? "" : "; ") + d;
    std::printf("  differs from LLaMA-2's settings: %s\n", list.c_str());
  }
  const std::string sample = text.size() > language::all_instruction_texts().size()
                                 ? text[language::all_instruction_texts().size()]
                                 : text.front();
  std::printf("  e.g. %zu tokens for \"%s\"\n", tok.encode(sample).size(), sample.c_str());
  std::printf("Wrote %s\n", a.out.c_str());
}

}  // namespace

int run_train_text_tokenizer(int argc, char** argv) {
  CLI::App app{
      "Train the text tokenizer: SentencePiece (BPE by default) on the caption, question and "
      "instruction-template text with LLaMA-2's trainer and normaliser settings: its id layout "
      "(0 <unk>, 1 <s>, 2 </s>, no pad, bytes at 3..258), byte fallback, digits split, identity "
      "normalisation, a dummy prefix, whitespace kept. The result loads like LLaMA-2's "
      "tokenizer.model (language/text_tokenizer.h, docs/LANGUAGE.md). `occ-text-tokenizer --serve "
      "MODEL` serves encode/decode to the torch commands.",
      "occ train text-tokenizer"};
  TextTokenizerArgs a;
  app.add_option("--captions,-c", a.captions, "captions.jsonl of occ caption (repeatable)");
  app.add_option("--questions,-q", a.questions, "qa.json of occ qa-generate (repeatable)");
  app.add_option("--out,-o", a.out, "SentencePiece .model to write (atomically)")->required();
  app.add_option("--vocab-size", a.options.vocab_size,
                 "Pieces, incl. 3 specials and 256 byte pieces")
      ->capture_default_str();
  app.add_option("--model-type", a.options.model_type, "bpe, unigram, word or char")
      ->check(CLI::IsMember({"bpe", "unigram", "word", "char"}))
      ->capture_default_str();
  app.callback([&a] { train(a); });
  return run_cli(app, argc, argv);
}

}  // namespace occ::app

int main(int argc, char** argv) {
  // `occ-text-tokenizer --serve MODEL`: the text tokenizer of a torch process
  // (language/text_tokenizer_process.h), JSON lines on stdin/stdout until stdin ends.
  if (argc >= 2 && std::string(argv[1]) == "--serve") {
    if (argc != 3) {
      std::fprintf(stderr, "usage: occ-text-tokenizer --serve MODEL\n");
      return 2;
    }
    // Ctrl-C in the terminal reaches the whole process group: the torch process finishes its
    // step and may still need text, so the server ends only when its input does.
    std::signal(SIGINT, SIG_IGN);
    return occ::language::serve_text_tokenizer(argv[2], stdin, stdout);
  }
  return occ::app::run_train_text_tokenizer(argc, argv);
}
