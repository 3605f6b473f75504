// The text tokenizer for processes that load libtorch: Debian's libsentencepiece carries
// protobuf-lite, which crashes next to libtorch's protobuf, so the torch plugin never links
// SentencePiece. Instead it starts the occ-text-tokenizer executable (`--serve MODEL`) as a child
// process and talks to it over a socket, one JSON line per request (docs/LANGUAGE.md, "The text
// tokenizer in a torch process"). No SentencePiece and no torch here (occ_language).
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "language/text_codec.h"

namespace occ::language {

// $OCC_TEXT_TOKENIZER when set, else occ-text-tokenizer next to the running executable.
std::filesystem::path default_text_tokenizer_program();

class TextTokenizerProcess : public TextCodec {
 public:
  // Starts `program --serve model` and waits for its first line. Throws occ::Error naming the
  // program when it is missing or not executable, or it exits before it is ready; naming the
  // model when the child cannot load it (its own message). `timeout_s` bounds every reply.
  static std::unique_ptr<TextTokenizerProcess> start(const std::filesystem::path& model,
                                                     std::filesystem::path program = {},
                                                     double timeout_s = 60);
  ~TextTokenizerProcess() override;  // closes the socket and reaps the child
  TextTokenizerProcess(const TextTokenizerProcess&) = delete;
  TextTokenizerProcess& operator=(const TextTokenizerProcess&) = delete;

  // Each throws occ::Error naming the model for a refused request, and naming the program when
  // the child has died or does not answer (its exit status or signal in the message).
  std::vector<int> encode(std::string_view text) const override;
  std::string decode(const std::vector<int>& ids) const override;
  TextVocabularyInfo info() const override { return info_; }

  pid_t pid() const { return pid_; }
  const std::filesystem::path& program() const { return program_; }
  const std::filesystem::path& model() const { return model_; }

 private:
  TextTokenizerProcess() = default;
  std::string request(const std::string& line) const;  // one reply line
  std::string read_line(const char* doing) const;
  [[noreturn]] void child_failed(const char* doing) const;

  std::filesystem::path program_, model_;
  mutable pid_t pid_ = -1;  // -1 once reaped
  int fd_ = -1;
  double timeout_s_ = 60;
  TextVocabularyInfo info_;
  mutable std::mutex mutex_;
  mutable std::string buffer_;  // bytes read past the last line
  mutable bool dead_ = false;
  mutable std::string exit_how_;  // "exited with status 1", once reaped
};

}  // namespace occ::language
