#include "language/text_tokenizer.h"

#include <sentencepiece_processor.h>
#include <sentencepiece_trainer.h>

#include <nlohmann/json.hpp>

#include "language/internal/digest.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::language {

struct TextTokenizer::Impl {
  sentencepiece::SentencePieceProcessor sp;
  std::string fingerprint, source;
};

TextTokenizer::TextTokenizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TextTokenizer::~TextTokenizer() = default;
TextTokenizer::TextTokenizer(TextTokenizer&&) noexcept = default;
TextTokenizer& TextTokenizer::operator=(TextTokenizer&&) noexcept = default;

TextTokenizer TextTokenizer::from_bytes(std::string bytes, const std::string& where) {
  auto impl = std::make_unique<Impl>();
  const auto status = impl->sp.LoadFromSerializedProto(bytes);
  if (!status.ok())
    throw Error(where, "not a SentencePiece model: " + std::string(status.message()));
  if (impl->sp.GetPieceSize() < 1) throw Error(where, "SentencePiece model has no pieces");
  impl->fingerprint = internal::fnv1a64_hex(bytes);
  impl->source = where;
  return TextTokenizer(std::move(impl));
}

TextTokenizer TextTokenizer::load(const std::filesystem::path& model) {
  return from_bytes(read_file(model), model.string());
}

int TextTokenizer::size() const {
  return impl_->sp.GetPieceSize();
}
int TextTokenizer::bos() const {
  return impl_->sp.bos_id();
}
int TextTokenizer::eos() const {
  return impl_->sp.eos_id();
}
int TextTokenizer::unk() const {
  return impl_->sp.unk_id();
}
int TextTokenizer::pad() const {
  return impl_->sp.pad_id();
}

std::vector<int> TextTokenizer::encode(std::string_view text) const {
  std::vector<int> ids;
  const auto status = impl_->sp.Encode(text, &ids);
  if (!status.ok())
    throw Error(impl_->source, "cannot encode text: " + std::string(status.message()));
  return ids;
}

std::string TextTokenizer::decode(const std::vector<int>& ids) const {
  for (int id : ids)
    if (id < 0 || id >= size())
      throw Error(impl_->source, "text id " + std::to_string(id) + " is outside [0, " +
                                     std::to_string(size()) + ")");
  std::string out;
  const auto status = impl_->sp.Decode(ids, &out);
  if (!status.ok())
    throw Error(impl_->source, "cannot decode ids: " + std::string(status.message()));
  return out;
}

std::string TextTokenizer::piece(int id) const {
  if (id < 0 || id >= size())
    throw Error(impl_->source, "text id " + std::to_string(id) + " is outside the model");
  return impl_->sp.IdToPiece(id);
}

const std::string& TextTokenizer::fingerprint() const {
  return impl_->fingerprint;
}
const std::string& TextTokenizer::source() const {
  return impl_->source;
}

TextVocabularyInfo TextTokenizer::info() const {
  TextVocabularyInfo t;
  t.size = size();
  t.bos = bos();
  t.eos = eos();
  t.unk = unk();
  t.pad = pad();
  t.file = std::filesystem::path(source()).filename().string();
  t.fingerprint = fingerprint();
  return t;
}

// Defined here, not in vocabulary.cpp: it is the only part of Vocabulary that needs SentencePiece.
void Vocabulary::check_text_tokenizer_file(const std::filesystem::path& model) const {
  check_text(TextTokenizer::load(model).info(), model.string());
}

namespace {

class VectorIterator : public sentencepiece::SentenceIterator {
 public:
  explicit VectorIterator(const std::vector<std::string>& v) : v_(v) {}
  bool done() const override { return i_ >= v_.size(); }
  void Next() override { ++i_; }
  const std::string& value() const override { return v_[i_]; }
  sentencepiece::util::Status status() const override { return {}; }  // no OkStatus() in 0.1.97

 private:
  const std::vector<std::string>& v_;
  size_t i_ = 0;
};

}  // namespace

void train_text_tokenizer(const std::vector<std::string>& sentences,
                          const TextTokenizerTrainOptions& o, const std::filesystem::path& out) {
  const std::string where = out.string();
  if (sentences.empty()) throw Error(where, "no text to train the text tokenizer on");
  if (o.vocab_size < 8) throw Error(where, "--vocab-size must be at least 8");
  // The LLaMA-2 layout of the ids every model here shares: 0 <unk>, 1 <s>, 2 </s>, no pad.
  const std::unordered_map<std::string, std::string> args = {
      {"model_type", o.model_type},
      {"vocab_size", std::to_string(o.vocab_size)},
      {"character_coverage", std::to_string(o.character_coverage)},
      {"unk_id", "0"},
      {"bos_id", "1"},
      {"eos_id", "2"},
      {"pad_id", "-1"},
      {"input_sentence_size", "2000000"},
      {"shuffle_input_sentence", "true"},
      // Digits split one by one (as LLaMA's tokenizer does) so counts stay compositional.
      {"split_digits", "true"},
      {"byte_fallback", "true"},
      {"num_threads", "1"},
      {"minloglevel", "2"},
  };
  VectorIterator it(sentences);
  std::string model;
  const auto status = sentencepiece::SentencePieceTrainer::Train(args, &it, &model);
  if (!status.ok())
    throw Error(where, "SentencePiece training failed: " + std::string(status.message()));
  // Load what was trained before writing it: a model that does not load is never written.
  (void)TextTokenizer::from_bytes(model, where);
  write_file_atomic(out, model.data(), model.size());
}

namespace {

// One line of `in` (without its newline); false at the end of the input.
bool read_line(std::FILE* in, std::string& line) {
  line.clear();
  int c;
  while ((c = std::fgetc(in)) != EOF) {
    if (c == '\n') return true;
    line.push_back(char(c));
  }
  return !line.empty();
}

void write_line(std::FILE* out, const nlohmann::json& j) {
  const std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  std::fwrite(s.data(), 1, s.size(), out);
  std::fflush(out);
}

}  // namespace

// The protocol (docs/LANGUAGE.md, "The text tokenizer in a torch process"): the first line says
// {"ready": true, "size", "bos", "eos", "unk", "pad", "fingerprint", "file"} or {"error"}; then
// {"encode": "text"} -> {"ids": [...]}, {"decode": [ids]} -> {"text": "..."}, a bad request ->
// {"error": "..."} (and the server goes on).
int serve_text_tokenizer(const std::filesystem::path& model, std::FILE* in, std::FILE* out) {
  std::unique_ptr<TextTokenizer> tok;
  try {
    tok = std::make_unique<TextTokenizer>(TextTokenizer::load(model));
  } catch (const std::exception& e) {
    write_line(out, {{"error", e.what()}});
    return 1;
  }
  const TextVocabularyInfo info = tok->info();
  write_line(out, {{"ready", true},
                   {"size", info.size},
                   {"bos", info.bos},
                   {"eos", info.eos},
                   {"unk", info.unk},
                   {"pad", info.pad},
                   {"fingerprint", info.fingerprint},
                   {"file", info.file}});
  std::string line;
  while (read_line(in, line)) {
    try {
      const nlohmann::json req = nlohmann::json::parse(line);
      if (req.contains("encode")) {
        write_line(out, {{"ids", tok->encode(req.at("encode").get<std::string>())}});
      } else if (req.contains("decode")) {
        write_line(out, {{"text", tok->decode(req.at("decode").get<std::vector<int>>())}});
      } else {
        write_line(out, {{"error", "unknown request (encode or decode)"}});
      }
    } catch (const std::exception& e) {
      write_line(out, {{"error", e.what()}});
    }
  }
  return 0;
}

}  // namespace occ::language
