#include "language/text_tokenizer.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>

#include <sentencepiece_processor.h>
#include <sentencepiece_trainer.h>

#include <nlohmann/json.hpp>

#include "language/internal/digest.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::language {

namespace {

// The two messages of the model file (sentencepiece_model.proto) that say how it was trained,
// read from the protobuf wire format directly: Debian's libsentencepiece-dev ships no
// sentencepiece_model.pb.h. ModelProto: 2 trainer_spec, 3 normalizer_spec (1 pieces, skipped).
class Wire {
 public:
  Wire(const char* p, const char* end, const std::string& where) : p_(p), end_(end), w_(where) {}
  bool done() const { return p_ >= end_; }
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) fail();
      const auto b = uint8_t(*p_++);
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    fail();
  }
  // One field: its number and wire type; the value is read by the caller or skipped.
  std::pair<uint32_t, int> key() {
    const uint64_t k = varint();
    return {uint32_t(k >> 3), int(k & 7)};
  }
  Wire sub() {
    const uint64_t n = varint();
    if (n > uint64_t(end_ - p_)) fail();
    Wire w(p_, p_ + n, w_);
    p_ += n;
    return w;
  }
  std::string bytes() {
    Wire w = sub();
    return std::string(w.p_, w.end_);
  }
  float fixed32() {
    if (end_ - p_ < 4) fail();
    float f;
    std::memcpy(&f, p_, 4);  // little-endian, as protobuf writes it
    p_ += 4;
    return f;
  }
  void skip(int type) {
    switch (type) {
      case 0:
        varint();
        return;
      case 1:
        advance(8);
        return;
      case 2:
        sub();
        return;
      case 5:
        advance(4);
        return;
      default:
        fail();
    }
  }

 private:
  void advance(long n) {
    if (end_ - p_ < n) fail();
    p_ += n;
  }
  [[noreturn]] void fail() const {
    throw Error(w_, "SentencePiece model: malformed trainer or normaliser spec");
  }
  const char* p_;
  const char* end_;
  const std::string& w_;
};

void read_trainer_spec(Wire w, TextTokenizerSettings& s) {
  while (!w.done()) {
    const auto [field, type] = w.key();
    if (type == 0) {
      const uint64_t v = w.varint();
      const bool b = v != 0;
      const int i = int(int64_t(v));  // int32 fields: negative values are 64-bit two's complement
      switch (field) {
        case 3:
          s.model_type = v == 2 ? "bpe" : v == 3 ? "word" : v == 4 ? "char" : "unigram";
          break;
        case 4:
          s.vocab_size = i;
          break;
        case 20:
          s.max_sentencepiece_length = i;
          break;
        case 21:
          s.split_by_unicode_script = b;
          break;
        case 22:
          s.split_by_whitespace = b;
          break;
        case 23:
          s.split_by_number = b;
          break;
        case 24:
          s.treat_whitespace_as_suffix = b;
          break;
        case 25:
          s.split_digits = b;
          break;
        case 26:
          s.allow_whitespace_only_pieces = b;
          break;
        case 35:
          s.byte_fallback = b;
          break;
        case 40:
          s.unk_id = i;
          break;
        case 41:
          s.bos_id = i;
          break;
        case 42:
          s.eos_id = i;
          break;
        case 43:
          s.pad_id = i;
          break;
        default:
          break;
      }
    } else if (type == 5 && field == 10) {
      s.character_coverage = double(w.fixed32());
    } else {
      w.skip(type);
    }
  }
}

void read_normalizer_spec(Wire w, TextTokenizerSettings& s) {
  while (!w.done()) {
    const auto [field, type] = w.key();
    if (type == 2 && field == 1)
      s.normalizer = w.bytes();
    else if (type == 0 && field == 3)
      s.add_dummy_prefix = w.varint() != 0;
    else if (type == 0 && field == 4)
      s.remove_extra_whitespaces = w.varint() != 0;
    else
      w.skip(type);
  }
}

TextTokenizerSettings read_settings(const std::string& model, const std::string& where) {
  TextTokenizerSettings s;
  s.vocab_size = 8000;  // the proto default
  Wire w(model.data(), model.data() + model.size(), where);
  while (!w.done()) {
    const auto [field, type] = w.key();
    if (type == 2 && field == 2)
      read_trainer_spec(w.sub(), s);
    else if (type == 2 && field == 3)
      read_normalizer_spec(w.sub(), s);
    else
      w.skip(type);
  }
  return s;
}

}  // namespace

TextTokenizerSettings llama2_tokenizer_settings() {
  TextTokenizerSettings s;
  s.model_type = "bpe";
  s.vocab_size = 32000;
  s.byte_fallback = true;
  s.split_digits = true;
  s.allow_whitespace_only_pieces = true;
  s.split_by_whitespace = s.split_by_number = s.split_by_unicode_script = true;
  s.treat_whitespace_as_suffix = false;
  s.max_sentencepiece_length = 16;
  s.character_coverage = 0.99995;
  s.unk_id = 0;
  s.bos_id = 1;
  s.eos_id = 2;
  s.pad_id = -1;
  s.normalizer = "identity";
  s.add_dummy_prefix = true;
  s.remove_extra_whitespaces = false;
  return s;
}

std::vector<std::string> differences_from_llama2(const TextTokenizerSettings& s, bool with_size) {
  const TextTokenizerSettings l = llama2_tokenizer_settings();
  std::vector<std::string> out;
  auto cmp = [&out](const char* name, const std::string& a, const std::string& b) {
    if (a != b) out.push_back(std::string(name) + ": " + a + " (LLaMA-2: " + b + ")");
  };
  auto yn = [](bool b) { return std::string(b ? "true" : "false"); };
  cmp("model_type", s.model_type, l.model_type);
  if (with_size) {
    cmp("vocab_size", std::to_string(s.vocab_size), std::to_string(l.vocab_size));
    if (std::abs(s.character_coverage - l.character_coverage) > 1e-6)
      cmp("character_coverage", std::to_string(s.character_coverage),
          std::to_string(l.character_coverage));
  }
  cmp("byte_fallback", yn(s.byte_fallback), yn(l.byte_fallback));
  cmp("split_digits", yn(s.split_digits), yn(l.split_digits));
  cmp("allow_whitespace_only_pieces", yn(s.allow_whitespace_only_pieces),
      yn(l.allow_whitespace_only_pieces));
  cmp("split_by_whitespace", yn(s.split_by_whitespace), yn(l.split_by_whitespace));
  cmp("split_by_number", yn(s.split_by_number), yn(l.split_by_number));
  cmp("split_by_unicode_script", yn(s.split_by_unicode_script), yn(l.split_by_unicode_script));
  cmp("treat_whitespace_as_suffix", yn(s.treat_whitespace_as_suffix),
      yn(l.treat_whitespace_as_suffix));
  cmp("max_sentencepiece_length", std::to_string(s.max_sentencepiece_length),
      std::to_string(l.max_sentencepiece_length));
  cmp("unk_id", std::to_string(s.unk_id), std::to_string(l.unk_id));
  cmp("bos_id", std::to_string(s.bos_id), std::to_string(l.bos_id));
  cmp("eos_id", std::to_string(s.eos_id), std::to_string(l.eos_id));
  cmp("pad_id", std::to_string(s.pad_id), std::to_string(l.pad_id));
  cmp("normalizer", s.normalizer, l.normalizer);
  cmp("add_dummy_prefix", yn(s.add_dummy_prefix), yn(l.add_dummy_prefix));
  cmp("remove_extra_whitespaces", yn(s.remove_extra_whitespaces), yn(l.remove_extra_whitespaces));
  return out;
}

struct TextTokenizer::Impl {
  sentencepiece::SentencePieceProcessor sp;
  std::string fingerprint, source;
  TextTokenizerSettings settings;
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
  impl->settings = read_settings(bytes, where);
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

int TextTokenizer::piece_id(const std::string& piece) const {
  return impl_->sp.PieceToId(piece);
}

bool TextTokenizer::is_byte(int id) const {
  return id >= 0 && id < size() && impl_->sp.IsByte(id);
}

const TextTokenizerSettings& TextTokenizer::settings() const {
  return impl_->settings;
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
  if (o.num_threads < 1) throw Error(where, "the trainer needs at least 1 thread");
  // LLaMA-2's trainer and normaliser settings (llama2_tokenizer_settings), so that a model
  // trained here segments text as LLaMA-2's does: the id layout 0 <unk>, 1 <s>, 2 </s>, no pad;
  // identity normalisation (no NFKC folding), a dummy prefix "▁" before the text, runs of
  // whitespace kept (and whitespace-only pieces allowed).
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
      {"allow_whitespace_only_pieces", "true"},
      {"max_sentencepiece_length", "16"},
      {"normalization_rule_name", "identity"},
      {"add_dummy_prefix", "true"},
      {"remove_extra_whitespaces", "false"},
      {"num_threads", std::to_string(o.num_threads)},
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
