// What the world model needs of a text tokenizer: text -> ids, ids -> text, and the facts the
// unified vocabulary records. Two implementations: TextTokenizer (language/text_tokenizer.h,
// SentencePiece in this process; never in a process that loads libtorch) and
// TextTokenizerProcess (language/text_tokenizer_process.h, the same model served by the
// occ-text-tokenizer executable in a child process, what the torch plugin uses).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "language/vocabulary.h"

namespace occ::language {

class TextCodec {
 public:
  virtual ~TextCodec() = default;
  virtual std::vector<int> encode(std::string_view text) const = 0;
  // Throws occ::Error for an id outside [0, size).
  virtual std::string decode(const std::vector<int>& ids) const = 0;
  virtual TextVocabularyInfo info() const = 0;
};

}  // namespace occ::language
