#include "model/world_model_data.h"

#include <cmath>
#include <utility>

#include "scenes/error.h"

namespace occ::model {

size_t TrainingExample::loss_rows() const {
  size_t n = 0;
  for (int32_t t : target) n += t >= 0;
  return n;
}

VocabLayout vocab_layout(const language::Vocabulary& v) {
  using language::Special;
  VocabLayout l;
  l.text_tokens = v.text_size();
  l.scene_begin = v.scene_begin();
  l.scene_codes = v.scene_size();
  l.query_begin = v.query_id(0);
  l.action_begin = v.action_begin();
  l.action_bins = v.action_size();
  l.occ_begin = v.special(Special::Occ);
  l.occ_end = v.special(Special::OccEnd);
  l.act_begin = v.special(Special::Act);
  l.act_end = v.special(Special::ActEnd);
  l.bos = v.bos();
  l.eos = v.eos();
  return l;
}

WorldModelConfig with_vocabulary(WorldModelConfig config, const language::Vocabulary& v,
                                 const std::string& where) {
  const auto& s = v.scene_info();
  if (s.height != config.scene_tokens_x || s.width != config.scene_tokens_y)
    throw Error(where, "the vocabulary's scenes are " + std::to_string(s.height) + " x " +
                           std::to_string(s.width) + " tokens, the config " + config.name + "'s " +
                           std::to_string(config.scene_tokens_x) + " x " +
                           std::to_string(config.scene_tokens_y));
  config.vocab = vocab_layout(v);
  config.vocab_size = v.size();
  config.validate(where);
  return config;
}

void require_vocabulary(const WorldModelConfig& config, const language::Vocabulary& v,
                        const std::string& where) {
  const WorldModelConfig data = with_vocabulary(config, v, where);
  const VocabLayout &a = config.vocab, &b = data.vocab;
  const std::pair<const char*, std::pair<int, int>> keys[] = {
      {"vocab_size", {config.vocab_size, data.vocab_size}},
      {"vocab.text_tokens", {a.text_tokens, b.text_tokens}},
      {"vocab.scene_begin", {a.scene_begin, b.scene_begin}},
      {"vocab.scene_codes", {a.scene_codes, b.scene_codes}},
      {"vocab.action_begin", {a.action_begin, b.action_begin}},
      {"vocab.action_bins", {a.action_bins, b.action_bins}},
      {"vocab.bos", {a.bos, b.bos}},
      {"vocab.eos", {a.eos, b.eos}},
      {"vocab.occ_begin", {a.occ_begin, b.occ_begin}},
      {"vocab.occ_end", {a.occ_end, b.occ_end}},
      {"vocab.act_begin", {a.act_begin, b.act_begin}},
      {"vocab.act_end", {a.act_end, b.act_end}},
      {"vocab.query_begin", {a.query_begin, b.query_begin}},
  };
  for (const auto& [key, values] : keys) {
    if (values.first == values.second) continue;
    const std::string needed = "\"vocab_size\": " + std::to_string(data.vocab_size) +
                               ", \"vocab\": {\"text_tokens\": " + std::to_string(b.text_tokens) +
                               ", \"scene_begin\": " + std::to_string(b.scene_begin) +
                               ", \"scene_codes\": " + std::to_string(b.scene_codes) +
                               ", \"action_begin\": " + std::to_string(b.action_begin) +
                               ", \"action_bins\": " + std::to_string(b.action_bins) +
                               ", \"bos\": " + std::to_string(b.bos) +
                               ", \"eos\": " + std::to_string(b.eos) +
                               ", \"occ_begin\": " + std::to_string(b.occ_begin) +
                               ", \"occ_end\": " + std::to_string(b.occ_end) +
                               ", \"act_begin\": " + std::to_string(b.act_begin) +
                               ", \"act_end\": " + std::to_string(b.act_end) +
                               ", \"query_begin\": " + std::to_string(b.query_begin) + "}";
    const std::string text_file = v.text_info().file.empty() ? "" : " of " + v.text_info().file;
    throw Error(where, std::string("does not fit the data's vocabulary: ") + key + " is " +
                           std::to_string(values.first) + " in the config, " +
                           std::to_string(values.second) + " for the data (text tokenizer" +
                           text_file + ": " + std::to_string(v.text_size()) + " pieces; " +
                           std::to_string(v.scene_size()) + " scene codes; " +
                           std::to_string(v.action_bins_per_axis()) +
                           " action bins per axis). Train the text tokenizer and fit the action "
                           "bins to the config's sizes, or give a config with " +
                           needed);
  }
}

WorldModelData::WorldModelData(const Dataset& dataset, TokenCache cache, std::string cache_where,
                               language::Vocabulary vocabulary, language::ActionBins bins,
                               SequenceOptions options)
    : dataset_(&dataset),
      cache_(std::move(cache)),
      cache_where_(std::move(cache_where)),
      vocabulary_(std::move(vocabulary)),
      bins_(std::move(bins)),
      options_(options) {
  language::SceneVocabularyInfo info;
  info.codebook_size = cache_.codebook_size;
  info.height = cache_.height;
  info.width = cache_.width;
  vocabulary_.check_scene(info, cache_where_);
  vocabulary_.check_actions(bins_, "action bins");
  if (options_.history_frames < 1 || options_.future_frames < 1)
    throw Error("world model sequences", "history and future frames must be at least 1");
}

std::vector<SampleRef> WorldModelData::samples(const std::string& split) const {
  return split_samples(*dataset_, split, {options_.history_frames, options_.future_frames});
}

std::vector<int32_t> WorldModelData::scene_ids(const Scene& scene, int frame) const {
  const Frame& f = scene.frames.at(size_t(frame));
  const long row = cache_.find(scene.name, f.token);
  if (row < 0)
    throw Error(cache_where_, "has no tokens of " + scene.name + "/" + f.token +
                                  " (tokenize the dataset again: occ tokenize DATASET -o DIR)");
  const size_t n = size_t(cache_.height) * size_t(cache_.width);
  std::vector<int32_t> ids(n);
  const int32_t* codes = cache_.codes.data() + size_t(row) * n;
  for (size_t i = 0; i < n; ++i) ids[i] = vocabulary_.scene_id(codes[i]);
  return ids;
}

std::vector<int32_t> WorldModelData::action_ids(const Scene& scene, int frame) const {
  const Frame& f = scene.frames.at(size_t(frame));
  if (f.ego_future.points.empty() || f.ego_future.valid.empty() || !f.ego_future.valid[0])
    throw Error(scene.name + "/" + f.token, "has no next ego position for its action tokens");
  const language::EncodedActions e =
      language::encode_waypoints(bins_, {f.ego_future.points[0]}, scene.name + "/" + f.token);
  std::vector<int32_t> ids;
  for (int t : e.tokens) ids.push_back(vocabulary_.action_id(t));
  return ids;
}

namespace {

// Appends causal tokens, each trained as the next token of the row before it.
void append_causal(TrainingExample& ex, const std::vector<int32_t>& ids) {
  for (int32_t id : ids) {
    if (!ex.tokens.ids.empty() && !ex.tokens.query.back()) ex.target.back() = id;
    ex.tokens.append(id);
    ex.target.push_back(-1);
    ex.scene_target.push_back(0);
  }
}

// A scene as input only: no row inside it is trained (each sees the whole scene under spatial
// attention), and the row before it predicts nothing either (its next token is scene token 0,
// which the queries or nothing predict).
void append_scene(TrainingExample& ex, const std::vector<int32_t>& ids) {
  ex.tokens.append_scene(ids);
  ex.target.insert(ex.target.end(), ids.size(), -1);
  ex.scene_target.insert(ex.scene_target.end(), ids.size(), 0);
}

// The query block that predicts `ids`: query i's target is scene token i.
void append_queries(TrainingExample& ex, int32_t first_query, const std::vector<int32_t>& ids) {
  ex.tokens.append_queries(first_query, int(ids.size()));
  ex.target.insert(ex.target.end(), ids.begin(), ids.end());
  ex.scene_target.insert(ex.scene_target.end(), ids.size(), 1);
}

}  // namespace

TrainingExample WorldModelData::world_model_example(const SampleRef& s) const {
  using language::Special;
  const Scene& scene = *s.scene;
  const int first = s.frame - options_.history_frames + 1;
  if (first < 0 || s.frame + options_.future_frames >= int(scene.frames.size()))
    throw Error(s.label(), "is not a sample of the protocol (" +
                               std::to_string(options_.history_frames) + " + " +
                               std::to_string(options_.future_frames) + " frames)");
  TrainingExample ex;
  ex.label = s.label();
  const int32_t occ = vocabulary_.special(Special::Occ),
                occ_end = vocabulary_.special(Special::OccEnd);
  const int32_t act = vocabulary_.special(Special::Act),
                act_end = vocabulary_.special(Special::ActEnd);
  if (vocabulary_.bos() >= 0) append_causal(ex, {vocabulary_.bos()});
  const int last = s.frame + options_.future_frames;
  for (int f = first; f <= last; ++f) {
    append_causal(ex, {occ});
    const std::vector<int32_t> scene_ids_f = scene_ids(scene, f);
    if (f > s.frame) append_queries(ex, vocabulary_.query_id(0), scene_ids_f);
    append_scene(ex, scene_ids_f);
    append_causal(ex, {occ_end});
    if (f == last) break;
    std::vector<int32_t> a{act};
    for (int32_t id : action_ids(scene, f)) a.push_back(id);
    a.push_back(act_end);
    append_causal(ex, a);
  }
  return ex;
}

TrainingExample WorldModelData::caption_example(const Scene& scene, int frame,
                                                const std::vector<int>& caption_ids) const {
  using language::Special;
  TrainingExample ex;
  ex.label = scene.name + "/" + scene.frames.at(size_t(frame)).token + " caption";
  if (vocabulary_.bos() >= 0) append_causal(ex, {vocabulary_.bos()});
  append_causal(ex, {vocabulary_.special(Special::Occ)});
  append_scene(ex, scene_ids(scene, frame));
  append_causal(ex, {vocabulary_.special(Special::OccEnd)});
  const size_t prompt = ex.tokens.size();
  std::vector<int32_t> text(caption_ids.begin(), caption_ids.end());
  text.push_back(vocabulary_.eos());
  append_causal(ex, text);
  // Only the caption is trained: the prompt's markers are the world-model objective's business.
  for (size_t i = 0; i + 1 < prompt; ++i) ex.target[i] = -1;
  return ex;
}

TokenSequence WorldModelData::forecast_prompt(const SampleRef& s) const {
  using language::Special;
  const Scene& scene = *s.scene;
  const int first = s.frame - options_.history_frames + 1;
  if (first < 0) throw Error(s.label(), "has fewer than history_frames frames before it");
  TokenSequence seq;
  if (vocabulary_.bos() >= 0) seq.append(vocabulary_.bos());
  for (int f = first; f <= s.frame; ++f) {
    seq.append(vocabulary_.special(Special::Occ));
    seq.append_scene(scene_ids(scene, f));
    seq.append(vocabulary_.special(Special::OccEnd));
    seq.append(vocabulary_.special(Special::Act));
    if (f == s.frame) break;
    seq.append(action_ids(scene, f));
    seq.append(vocabulary_.special(Special::ActEnd));
  }
  return seq;
}

TokenSequence WorldModelData::qa_prompt(const Scene& scene, int frame,
                                        const std::vector<int>& prompt) const {
  using language::Special;
  TokenSequence seq;
  if (vocabulary_.bos() >= 0) seq.append(vocabulary_.bos());
  seq.append(vocabulary_.special(Special::Occ));
  seq.append_scene(scene_ids(scene, frame));
  seq.append(vocabulary_.special(Special::OccEnd));
  seq.append(vocabulary_.special(Special::User));
  seq.append(std::vector<int32_t>(prompt.begin(), prompt.end()));
  seq.append(vocabulary_.special(Special::Assistant));
  return seq;
}

namespace {
// An example from a prompt and the answer after it: only the answer's tokens are targets.
TrainingExample prompt_and_answer(const TokenSequence& prompt, const std::vector<int32_t>& answer,
                                  std::string label) {
  TrainingExample ex;
  ex.tokens = prompt;
  ex.target.assign(prompt.size(), -1);
  ex.scene_target.assign(prompt.size(), 0);
  ex.label = std::move(label);
  for (int32_t id : answer) {
    ex.target.back() = id;
    ex.tokens.append(id);
    ex.target.push_back(-1);
    ex.scene_target.push_back(0);
  }
  return ex;
}
}  // namespace

TrainingExample WorldModelData::qa_example(const Scene& scene, int frame,
                                           const std::vector<int>& prompt,
                                           const std::vector<int>& answer) const {
  std::vector<int32_t> a(answer.begin(), answer.end());
  a.push_back(vocabulary_.eos());
  return prompt_and_answer(qa_prompt(scene, frame, prompt), a,
                           scene.name + "/" + scene.frames.at(size_t(frame)).token + " qa");
}

TokenSequence WorldModelData::plan_prompt(const SampleRef& s,
                                          const std::vector<int>& prompt) const {
  using language::Special;
  TokenSequence seq = forecast_prompt(s);
  // forecast_prompt ends "... </occ> <act>": planning asks instead.
  seq.ids.pop_back();
  seq.positions.pop_back();
  seq.block.pop_back();
  seq.query.pop_back();
  --seq.next_position;
  seq.append(vocabulary_.special(Special::User));
  seq.append(std::vector<int32_t>(prompt.begin(), prompt.end()));
  seq.append(vocabulary_.special(Special::Assistant));
  return seq;
}

TrainingExample WorldModelData::plan_example(const SampleRef& s,
                                             const std::vector<int>& prompt) const {
  using language::Special;
  if (s.frame + options_.future_frames >= int(s.scene->frames.size()))
    throw Error(s.label(), "has no " + std::to_string(options_.future_frames) + " future frames");
  std::vector<int32_t> answer{vocabulary_.special(Special::Act)};
  for (int t = 0; t < options_.future_frames; ++t)
    for (int32_t id : action_ids(*s.scene, s.frame + t)) answer.push_back(id);
  answer.push_back(vocabulary_.special(Special::ActEnd));
  answer.push_back(vocabulary_.eos());
  return prompt_and_answer(plan_prompt(s, prompt), answer, s.label() + " plan");
}

std::vector<Eigen::Vector2d> chain_step_displacements(const std::vector<Eigen::Vector2d>& steps) {
  std::vector<Eigen::Vector2d> out;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double heading = 0;
  for (const Eigen::Vector2d& d : steps) {
    const double c = std::cos(heading), s = std::sin(heading);
    position += Eigen::Vector2d(c * d.x() - s * d.y(), s * d.x() + c * d.y());
    out.push_back(position);
    if (d.norm() > 1e-3) heading += 2 * std::atan2(d.y(), d.x());
  }
  return out;
}

}  // namespace occ::model
