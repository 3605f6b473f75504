// The text tokenizer: a SentencePiece model, either trained here (BPE on the caption, question
// and instruction-template text) or LLaMA-2's own tokenizer.model, through the same loader.
// SentencePiece's types stay in text_tokenizer.cpp.
#pragma once

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "language/text_codec.h"
#include "language/vocabulary.h"

namespace occ::language {

class TextTokenizer : public TextCodec {
 public:
  // Throws occ::Error naming the file when it is missing or not a SentencePiece model.
  static TextTokenizer load(const std::filesystem::path& model);
  // A serialised model (the bytes of a .model file); `where` names it in errors.
  static TextTokenizer from_bytes(std::string bytes, const std::string& where);
  ~TextTokenizer() override;
  TextTokenizer(TextTokenizer&&) noexcept;
  TextTokenizer& operator=(TextTokenizer&&) noexcept;

  int size() const;
  int bos() const;  // -1 when the model has none
  int eos() const;
  int unk() const;
  int pad() const;
  std::vector<int> encode(std::string_view text) const override;
  std::string decode(
      const std::vector<int>& ids) const override;  // throws for an id outside [0, size())
  std::string piece(int id) const;
  // FNV-1a 64 of the model bytes, hex: identifies the model in a Vocabulary.
  const std::string& fingerprint() const;
  const std::string& source() const;  // file or `where` it came from
  TextVocabularyInfo info() const override;

 private:
  struct Impl;
  explicit TextTokenizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct TextTokenizerTrainOptions {
  int vocab_size = 1000;           // small corpora (a few generated scenes) support about 1200
  std::string model_type = "bpe";  // bpe | unigram | word | char
  double character_coverage = 1.0;
};

// Trains a model on `sentences` and writes it to `out` atomically. Throws occ::Error naming
// `out` when SentencePiece refuses (e.g. the vocabulary size exceeds what the text supports).
void train_text_tokenizer(const std::vector<std::string>& sentences,
                          const TextTokenizerTrainOptions& options,
                          const std::filesystem::path& out);

// The server side of TextTokenizerProcess (language/text_tokenizer_process.h): loads `model`, then
// answers one JSON request per line of `in` with one JSON line on `out` until `in` ends
// (`occ-text-tokenizer --serve MODEL`). Returns the exit status: 0 at the end of `in`, 1 when
// the model cannot be loaded (after writing {"error": ...}).
int serve_text_tokenizer(const std::filesystem::path& model, std::FILE* in, std::FILE* out);

}  // namespace occ::language
