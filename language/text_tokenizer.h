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

// The trainer and normaliser settings a SentencePiece model file records (its TrainerSpec and
// NormalizerSpec), read from the file itself. Defaults are protobuf's for absent fields.
struct TextTokenizerSettings {
  std::string model_type = "unigram";  // unigram | bpe | word | char
  int vocab_size = 0;
  bool byte_fallback = false, split_digits = false, allow_whitespace_only_pieces = false;
  bool split_by_whitespace = true, split_by_number = true, split_by_unicode_script = true;
  bool treat_whitespace_as_suffix = false;
  int max_sentencepiece_length = 16;
  double character_coverage = 0.9995;
  int unk_id = 0, bos_id = 1, eos_id = 2, pad_id = -1;
  std::string normalizer = "";  // normaliser rule name: "identity", "nmt_nfkc", ...
  bool add_dummy_prefix = true, remove_extra_whitespaces = true;
};

// LLaMA-2's tokenizer.model as Meta trained it (its TrainerSpec / NormalizerSpec, as dumped by
// sentencepiece_model_pb2 from the released file): BPE, 32000 pieces, byte fallback, digits
// split, whitespace-only pieces allowed, character coverage 0.99995, unk 0 / bos 1 / eos 2 /
// no pad; identity normalisation with a dummy prefix and extra whitespace kept.
TextTokenizerSettings llama2_tokenizer_settings();
// The settings where `s` differs from LLaMA-2's, as "name: value (LLaMA-2: value)"; the vocabulary
// size and character coverage are left out unless `with_size` (they depend on the corpus).
std::vector<std::string> differences_from_llama2(const TextTokenizerSettings& s,
                                                 bool with_size = false);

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
  int piece_id(const std::string& piece) const;  // unk() when the model has no such piece
  bool is_byte(int id) const;                    // a byte-fallback piece <0xNN>
  // The trainer / normaliser settings recorded in the model file.
  const TextTokenizerSettings& settings() const;
  // FNV-1a 64 of the model bytes, hex: identifies the model in a Vocabulary.
  const std::string& fingerprint() const;
  const std::string& source() const;  // file or `where` it came from
  TextVocabularyInfo info() const override;

 private:
  struct Impl;
  explicit TextTokenizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Everything else is LLaMA-2's setting (llama2_tokenizer_settings): byte fallback, split digits,
// whitespace-only pieces, identity normalisation, dummy prefix, whitespace kept, ids 0/1/2, no pad.
struct TextTokenizerTrainOptions {
  int vocab_size = 1000;            // small corpora (a few generated scenes) support about 1200
  std::string model_type = "bpe";   // bpe | unigram | word | char
  double character_coverage = 1.0;  // LLaMA-2: 0.99995 over a web-scale corpus
  int num_threads = 1;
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
