#include "language/vocabulary.h"

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::language {
namespace {

using nlohmann::json;

// The fixed specials, in Special's order; their ids are special_begin() + index.
constexpr int kNumFixed = 9;
const char* fixed_special(int i) {
  static const char* const names[kNumFixed] = {
      "<occ>", "</occ>", "<act>", "</act>", "<system>", "<user>", "<assistant>", "<eot>", "<pad>"};
  return names[i];
}

std::string str(int v) {
  return std::to_string(v);
}

}  // namespace

void Vocabulary::layout() {
  scene_begin_ = text_.size;
  action_begin_ = scene_begin_ + scene_.codebook_size;
  special_begin_ = action_begin_ + 2 * action_bins_;
  specials_.clear();
  for (int i = 0; i < kNumFixed; ++i) specials_.push_back(fixed_special(i));
  bos_ = text_.bos;
  eos_ = text_.eos;
  if (bos_ < 0) {
    bos_ = special_begin_ + int(specials_.size());
    specials_.push_back("<bos>");
  }
  if (eos_ < 0) {
    eos_ = special_begin_ + int(specials_.size());
    specials_.push_back("<eos>");
  }
  for (int i = 0; i < num_queries(); ++i) specials_.push_back("<que_" + str(i) + ">");
}

Vocabulary Vocabulary::create(const TextVocabularyInfo& text, const SceneVocabularyInfo& scene,
                              const ActionBins& actions) {
  const std::string where = "vocabulary";
  if (text.size < 1) throw Error(where, "the text tokenizer has no pieces");
  for (int id : {text.bos, text.eos, text.unk, text.pad})
    if (id >= text.size) throw Error(where, "a text special id lies outside the text pieces");
  if (scene.codebook_size < 1) throw Error(where, "the scene codebook size must be positive");
  if (scene.height < 1 || scene.width < 1)
    throw Error(where, "the scene token grid must be at least 1 x 1");
  check_action_bins(actions, where + " (action bins)");
  Vocabulary v;
  v.text_ = text;
  v.scene_ = scene;
  v.action_bins_ = actions.bins_per_axis();
  v.action_fingerprint_ = actions.fingerprint();
  v.layout();
  return v;
}

int Vocabulary::scene_id(int code) const {
  if (code < 0 || code >= scene_.codebook_size)
    throw Error("vocabulary",
                "scene code " + str(code) + " is outside [0, " + str(scene_.codebook_size) + ")");
  return scene_begin_ + code;
}

int Vocabulary::scene_code(int id) const {
  if (id < scene_begin_ || id >= action_begin_)
    throw Error("vocabulary", "id " + str(id) + " is not a scene code");
  return id - scene_begin_;
}

int Vocabulary::action_id(int local) const {
  if (local < 0 || local >= 2 * action_bins_)
    throw Error("vocabulary",
                "action token " + str(local) + " is outside [0, " + str(2 * action_bins_) + ")");
  return action_begin_ + local;
}

int Vocabulary::action_local(int id) const {
  if (id < action_begin_ || id >= special_begin_)
    throw Error("vocabulary", "id " + str(id) + " is not an action token");
  return id - action_begin_;
}

int Vocabulary::special(Special s) const {
  return special_begin_ + int(s);
}

int Vocabulary::query_id(int i) const {
  if (i < 0 || i >= num_queries())
    throw Error("vocabulary",
                "scene query " + str(i) + " is outside [0, " + str(num_queries()) + ")");
  return size() - num_queries() + i;
}

TokenKind Vocabulary::kind(int id) const {
  if (id < 0 || id >= size())
    throw Error("vocabulary", "id " + str(id) + " is outside [0, " + str(size()) + ")");
  if (id < scene_begin_) return TokenKind::Text;
  if (id < action_begin_) return TokenKind::Scene;
  if (id < special_begin_) return TokenKind::Action;
  return TokenKind::Special;
}

std::string Vocabulary::token_name(int id) const {
  switch (kind(id)) {
    case TokenKind::Text:
      return "<text_" + str(id) + ">";
    case TokenKind::Scene:
      return "<scene_" + str(id - scene_begin_) + ">";
    case TokenKind::Action: {
      const int local = id - action_begin_;
      return local < action_bins_ ? "<act_x_" + str(local) + ">"
                                  : "<act_y_" + str(local - action_bins_) + ">";
    }
    case TokenKind::Special:
      break;
  }
  return specials_[size_t(id - special_begin_)];
}

std::vector<int> Vocabulary::wrap_scene(const std::vector<int32_t>& codes) const {
  std::vector<int> out;
  out.reserve(codes.size() + 2);
  out.push_back(special(Special::Occ));
  for (int32_t c : codes) out.push_back(scene_id(c));
  out.push_back(special(Special::OccEnd));
  return out;
}

std::vector<int> Vocabulary::wrap_actions(const std::vector<int>& local_tokens) const {
  std::vector<int> out;
  out.reserve(local_tokens.size() + 2);
  out.push_back(special(Special::Act));
  for (int t : local_tokens) out.push_back(action_id(t));
  out.push_back(special(Special::ActEnd));
  return out;
}

void Vocabulary::check_text(const TextVocabularyInfo& t, const std::string& where) const {
  if (t.size != text_.size)
    throw Error(where, "text tokenizer has " + str(t.size) + " pieces, the vocabulary expects " +
                           str(text_.size) + " (" + text_.file + ")");
  if (!text_.fingerprint.empty() && t.fingerprint != text_.fingerprint)
    throw Error(where, "is not the text tokenizer this vocabulary was built with (fingerprint " +
                           t.fingerprint + ", expected " + text_.fingerprint + " of " + text_.file +
                           ")");
  if (t.bos != text_.bos || t.eos != text_.eos)
    throw Error(where, "text tokenizer's BOS/EOS ids differ from the vocabulary's");
}

void Vocabulary::check_scene(const SceneVocabularyInfo& s, const std::string& where) const {
  if (s.codebook_size != scene_.codebook_size)
    throw Error(where, "scene codebook has " + str(s.codebook_size) +
                           " codes, the vocabulary expects " + str(scene_.codebook_size));
  if (s.height != scene_.height || s.width != scene_.width)
    throw Error(where, "scene token grid is " + str(s.height) + " x " + str(s.width) +
                           ", the vocabulary expects " + str(scene_.height) + " x " +
                           str(scene_.width));
  if (!s.tokenizer_step.empty() && !scene_.tokenizer_step.empty() &&
      s.tokenizer_step != scene_.tokenizer_step)
    throw Error(where, "scene tokens come from tokenizer step " + s.tokenizer_step +
                           ", the vocabulary was built for step " + scene_.tokenizer_step);
}

void Vocabulary::check_actions(const ActionBins& a, const std::string& where) const {
  if (a.bins_per_axis() != action_bins_)
    throw Error(where, "has " + str(a.bins_per_axis()) +
                           " action bins per axis, the vocabulary expects " + str(action_bins_));
  if (a.fingerprint() != action_fingerprint_)
    throw Error(where, "action bins differ from the vocabulary's (fingerprint " + a.fingerprint() +
                           ", expected " + action_fingerprint_ + ")");
}

void Vocabulary::check_action_file(const std::filesystem::path& actions_json) const {
  check_actions(read_action_bins(actions_json), actions_json.string());
}

std::string Vocabulary::to_json() const {
  json j;
  j["format"] = "occllama-vocabulary";
  j["format_version"] = 1;
  j["size"] = size();
  j["bos"] = bos_;
  j["eos"] = eos_;
  j["text"] = {{"begin", 0},         {"size", text_.size},
               {"bos", text_.bos},   {"eos", text_.eos},
               {"unk", text_.unk},   {"pad", text_.pad},
               {"file", text_.file}, {"fingerprint", text_.fingerprint}};
  j["scene"] = {{"begin", scene_begin_},
                {"size", scene_.codebook_size},
                {"height", scene_.height},
                {"width", scene_.width},
                {"tokenizer_step", scene_.tokenizer_step}};
  j["action"] = {{"begin", action_begin_},
                 {"size", 2 * action_bins_},
                 {"bins_per_axis", action_bins_},
                 {"fingerprint", action_fingerprint_}};
  j["special"] = {{"begin", special_begin_}, {"tokens", specials_}};
  return j.dump();
}

Vocabulary Vocabulary::from_json(const std::string& text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(where, std::string("vocabulary is not valid JSON: ") + e.what());
  }
  Vocabulary v;
  try {
    if (!j.is_object() || j.value("format", "") != "occllama-vocabulary")
      throw Error(where, "not a vocabulary (format is not occllama-vocabulary)");
    if (j.at("format_version").get<int>() != 1)
      throw Error(where, "unsupported vocabulary format_version " + j.at("format_version").dump());
    const json& t = j.at("text");
    v.text_.size = t.at("size").get<int>();
    v.text_.bos = t.at("bos").get<int>();
    v.text_.eos = t.at("eos").get<int>();
    v.text_.unk = t.at("unk").get<int>();
    v.text_.pad = t.at("pad").get<int>();
    v.text_.file = t.at("file").get<std::string>();
    v.text_.fingerprint = t.at("fingerprint").get<std::string>();
    const json& s = j.at("scene");
    v.scene_.codebook_size = s.at("size").get<int>();
    v.scene_.height = s.at("height").get<int>();
    v.scene_.width = s.at("width").get<int>();
    v.scene_.tokenizer_step = s.at("tokenizer_step").get<std::string>();
    const json& a = j.at("action");
    v.action_bins_ = a.at("bins_per_axis").get<int>();
    v.action_fingerprint_ = a.at("fingerprint").get<std::string>();
    if (v.text_.size < 1 || v.scene_.codebook_size < 1 || v.scene_.height < 1 ||
        v.scene_.width < 1 || v.action_bins_ < 2)
      throw Error(where, "vocabulary has an empty text, scene or action range");
    for (int id : {v.text_.bos, v.text_.eos, v.text_.unk, v.text_.pad})
      if (id < -1 || id >= v.text_.size)
        throw Error(where, "vocabulary's text special ids lie outside the text range");
    v.layout();
    // The stored layout must be the one these parameters give: a hand-edited or foreign file
    // with shifted ranges would silently map ids to the wrong tokens.
    if (j.at("size").get<int>() != v.size() || s.at("begin").get<int>() != v.scene_begin_ ||
        a.at("begin").get<int>() != v.action_begin_ ||
        a.at("size").get<int>() != 2 * v.action_bins_ ||
        j.at("special").at("begin").get<int>() != v.special_begin_ ||
        j.at("special").at("tokens").get<std::vector<std::string>>() != v.specials_ ||
        j.at("bos").get<int>() != v.bos_ || j.at("eos").get<int>() != v.eos_ ||
        t.at("begin").get<int>() != 0)
      throw Error(where, "vocabulary layout is inconsistent with its text, scene and action sizes");
  } catch (const json::exception& e) {
    throw Error(where, std::string("malformed vocabulary: ") + e.what());
  }
  return v;
}

void Vocabulary::write(const std::filesystem::path& path) const {
  write_text_atomic(path, json::parse(to_json()).dump(1) + "\n");
}

Vocabulary Vocabulary::read(const std::filesystem::path& path) {
  return from_json(read_file(path), path.string());
}

void Vocabulary::store_in(std::map<std::string, std::string>& metadata) const {
  metadata[kMetadataKey] = to_json();
}

Vocabulary Vocabulary::from_metadata(const std::map<std::string, std::string>& metadata,
                                     const std::string& where) {
  const auto it = metadata.find(kMetadataKey);
  if (it == metadata.end())
    throw Error(where, std::string("has no ") + kMetadataKey + " entry in its __metadata__");
  return from_json(it->second, where);
}

}  // namespace occ::language
