// The unified occupancy-language-action vocabulary (the paper's section 3.2, FACTS.md section 7):
// one id space laid out as
//   [text pieces | scene codes (K, order-preserving) | action bins (2N) | special tokens]
// Text comes first so a LLaMA checkpoint's embedding rows keep their ids; BOS/EOS are the text
// tokenizer's own when it has them, else specials. Specials: <occ> </occ> <act> </act>, the chat
// markers <system> <user> <assistant> <eot>, <pad>, then the S = H/r x W/r scene queries
// <que_0> .. <que_{S-1}> (Algorithm 1 of the paper appends all S after <occ>).
//
// A Vocabulary records what it was built from (text tokenizer fingerprint and size, codebook
// size and token grid, action-bin fingerprint) so that a mismatching tokenizer, token cache or
// action file is rejected with the file named instead of silently training on wrong ids.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "language/actions.h"

namespace occ::language {

// What the vocabulary needs to know of a text tokenizer (TextTokenizer::info() gives it).
struct TextVocabularyInfo {
  int size = 0;            // pieces; ids [0, size)
  int bos = -1, eos = -1;  // -1: the tokenizer has none (the vocabulary adds specials)
  int unk = -1, pad = -1;
  std::string file;         // where it was loaded from (informational)
  std::string fingerprint;  // TextTokenizer::fingerprint()
};

// The scene tokenizer's side: codebook size K and the token grid (H/r x W/r).
struct SceneVocabularyInfo {
  int codebook_size = 0;
  int height = 0, width = 0;
  std::string tokenizer_step;  // the token cache's tokenizer_step; "" = not checked
};

enum class TokenKind { Text, Scene, Action, Special };

enum class Special { Occ, OccEnd, Act, ActEnd, System, User, Assistant, EndOfTurn, Pad };

class Vocabulary {
 public:
  // Throws occ::Error when an input is empty or inconsistent (K < 1, N < 2, ...).
  static Vocabulary create(const TextVocabularyInfo& text, const SceneVocabularyInfo& scene,
                           const ActionBins& actions);

  int size() const { return special_begin_ + int(specials_.size()); }

  // Text: ids [0, text_size()).
  int text_size() const { return text_.size; }
  int bos() const { return bos_; }
  int eos() const { return eos_; }
  // Scene codes: id = scene_begin() + code.
  int scene_begin() const { return scene_begin_; }
  int scene_size() const { return scene_.codebook_size; }
  int scene_id(int code) const;  // throws occ::Error for a code outside [0, K)
  int scene_code(int id) const;  // throws for an id that is not a scene code
  // Actions: id = action_begin() + local token of language/actions.h.
  int action_begin() const { return action_begin_; }
  int action_size() const { return 2 * action_bins_; }
  int action_bins_per_axis() const { return action_bins_; }
  int action_id(int local) const;  // throws outside [0, 2N)
  int action_local(int id) const;  // throws for an id that is not an action token
  // Specials.
  int special_begin() const { return special_begin_; }
  int special(Special s) const;
  int num_queries() const { return scene_.height * scene_.width; }  // S
  int query_id(int i) const;  // <que_i>, throws outside [0, S)

  TokenKind kind(int id) const;  // throws outside [0, size())
  // "<occ>", "<que_3>", "<scene_17>", "<act_x_5>", "<act_y_0>", "<text_42>".
  std::string token_name(int id) const;

  // Sequence pieces for the world model: <occ> codes... </occ>; <act> tokens... </act>.
  std::vector<int> wrap_scene(const std::vector<int32_t>& codes) const;
  std::vector<int> wrap_actions(const std::vector<int>& local_tokens) const;

  const TextVocabularyInfo& text_info() const { return text_; }
  const SceneVocabularyInfo& scene_info() const { return scene_; }
  const std::string& action_fingerprint() const { return action_fingerprint_; }

  // The checks: each throws occ::Error naming `where` (the file) and the mismatch.
  void check_text(const TextVocabularyInfo& text, const std::string& where) const;
  void check_scene(const SceneVocabularyInfo& scene, const std::string& where) const;
  void check_actions(const ActionBins& actions, const std::string& where) const;
  // File conveniences: a SentencePiece model (link occ_text_tokenizer), an actions.json.
  void check_text_tokenizer_file(const std::filesystem::path& model) const;
  void check_action_file(const std::filesystem::path& actions_json) const;

  // JSON (schema in docs/LANGUAGE.md). from_json validates the layout; errors name `where`.
  std::string to_json() const;
  static Vocabulary from_json(const std::string& json, const std::string& where);
  void write(const std::filesystem::path& path) const;  // atomic
  static Vocabulary read(const std::filesystem::path& path);
  // As a safetensors "__metadata__" entry (string -> string): key kMetadataKey holds to_json().
  static constexpr const char* kMetadataKey = "occ_vocabulary";
  void store_in(std::map<std::string, std::string>& metadata) const;
  static Vocabulary from_metadata(const std::map<std::string, std::string>& metadata,
                                  const std::string& where);

  bool operator==(const Vocabulary& o) const { return to_json() == o.to_json(); }
  bool operator!=(const Vocabulary& o) const { return !(*this == o); }

 private:
  void layout();  // computes the ranges and specials from text_, scene_, action_bins_

  TextVocabularyInfo text_;
  SceneVocabularyInfo scene_;
  int action_bins_ = 0;
  std::string action_fingerprint_;
  int scene_begin_ = 0, action_begin_ = 0, special_begin_ = 0;
  int bos_ = -1, eos_ = -1;
  std::vector<std::string> specials_;  // names, id = special_begin_ + index
};

}  // namespace occ::language
