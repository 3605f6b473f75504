// The world model's sequences, built from the token cache (`occ tokenize DATASET`) and the
// dataset (poses -> action tokens, captions): what stage 2 trains on and what forecasting
// prompts with. Plain C++ (no torch). docs/MODEL.md "World model: sequences and training" has
// the layouts and why.
//
// World-model objective, one sample (the forecast protocol: history_frames observed frames, the
// last one the current frame, then future_frames predicted ones):
//   [<bos>]  per history frame h:  <occ> s_h (scene block) </occ> <act> ax ay </act>
//            per future frame f:   <occ> <que_0..S-1> (query block) s_f (scene block) </occ>
//                                  [<act> ax ay </act>  unless f is the last]
// The action of frame t is the ego's displacement over the next 0.5 s in the ego frame of t
// (Frame::ego_future.points[0]), two tokens (language/actions.h). Targets: query i -> code i of
// the scene after it (cross-entropy over the scene codes only, as generation picks from them);
// every other row whose next token is causal (a marker or an action) -> that token (over the
// whole vocabulary); rows inside a scene block and before a query carry no loss.
// Scene-caption objective: [<bos>] <occ> s (scene block) </occ> caption text <eos>, the loss on
// the caption and <eos> only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "analysis/protocol.h"
#include "language/actions.h"
#include "language/vocabulary.h"
#include "model/token_io.h"
#include "model/world_model.h"
#include "model/world_model_config.h"
#include "scenes/scene.h"

namespace occ::model {

// One training sequence and, per token, what its output is trained to predict.
struct TrainingExample {
  TokenSequence tokens;
  std::vector<int32_t> target;        // -1: no loss; else the vocabulary id to predict
  std::vector<uint8_t> scene_target;  // 1: the target is a scene code (CE over the codes)
  std::string label;                  // "scene-0001/<token>" for messages

  size_t loss_rows() const;
};

// The world model's vocabulary ids from the unified vocabulary (language/vocabulary.h), so the
// config's layout is the vocabulary's by construction.
VocabLayout vocab_layout(const language::Vocabulary& vocabulary);
// `config` with the vocabulary's layout and size (its decoder unchanged); throws occ::Error
// naming `where` when the vocabulary's scene grid differs from the config's.
WorldModelConfig with_vocabulary(WorldModelConfig config, const language::Vocabulary& vocabulary,
                                 const std::string& where);
// A new run's check: the config's vocab_size and vocab layout must be the vocabulary's (the
// embedding rows and the ids the model was built for). Throws occ::Error naming `where` (the
// config file) with the first key that differs, what the data's vocabulary is made of (text
// pieces, codes, bins) and the "vocab_size" / "vocab" that a config for this data needs.
void require_vocabulary(const WorldModelConfig& config, const language::Vocabulary& vocabulary,
                        const std::string& where);

struct SequenceOptions {
  int history_frames = 5;  // observed frames incl. the current one (2 s)
  int future_frames = 6;   // predicted frames (3 s)
};

class WorldModelData {
 public:
  // `cache_where` names the cache in errors. Throws occ::Error when the cache's grid or codebook
  // differ from the vocabulary's (a cache made by another tokenizer).
  WorldModelData(const Dataset& dataset, TokenCache cache, std::string cache_where,
                 language::Vocabulary vocabulary, language::ActionBins bins,
                 SequenceOptions options = {});

  const language::Vocabulary& vocabulary() const { return vocabulary_; }
  const language::ActionBins& action_bins() const { return bins_; }
  const SequenceOptions& options() const { return options_; }
  const Dataset& dataset() const { return *dataset_; }

  // The samples of a split under the forecast protocol (history + future frames in one scene).
  std::vector<SampleRef> samples(const std::string& split) const;

  // Vocabulary ids of frame `frame`'s scene (row-major token grid); throws naming the cache when
  // the frame is not in it.
  std::vector<int32_t> scene_ids(const Scene& scene, int frame) const;
  // The two action ids of frame `frame` (its next 0.5 s); throws when the frame has no next one.
  std::vector<int32_t> action_ids(const Scene& scene, int frame) const;

  TrainingExample world_model_example(const SampleRef& sample) const;
  // `caption_ids`: text-tokenizer ids of the frame's caption.
  TrainingExample caption_example(const Scene& scene, int frame,
                                  const std::vector<int>& caption_ids) const;
  // Stage 3, QA: [<bos>] <occ> s </occ> <user> prompt <assistant> answer <eos>, the loss on the
  // answer and <eos>. qa_prompt is the same up to <assistant> (what answering feeds).
  TrainingExample qa_example(const Scene& scene, int frame, const std::vector<int>& prompt,
                             const std::vector<int>& answer) const;
  TokenSequence qa_prompt(const Scene& scene, int frame, const std::vector<int>& prompt) const;
  // Stage 3, planning without scene prediction: the history frames (scenes and past actions, up
  // to the current frame's </occ>), then <user> prompt <assistant> <act> the future_frames
  // steps' action tokens </act> <eos>; the loss on the answer. plan_prompt stops at <assistant>.
  TrainingExample plan_example(const SampleRef& sample, const std::vector<int>& prompt) const;
  TokenSequence plan_prompt(const SampleRef& sample, const std::vector<int>& prompt) const;

  // The forecast prompt of `sample`: the history frames as in training, up to and including the
  // current frame's "</occ> <act>" (the model then plans the current step's action).
  TokenSequence forecast_prompt(const SampleRef& sample) const;

 private:
  const Dataset* dataset_;
  TokenCache cache_;
  std::string cache_where_;
  language::Vocabulary vocabulary_;
  language::ActionBins bins_;
  SequenceOptions options_;
};

// Chains per-step actions (each the displacement in the ego frame of its step's start) into
// cumulative waypoints in the ego frame of the first step. The heading change over a step is
// taken as twice the chord angle, exact for a circular arc.
std::vector<Eigen::Vector2d> chain_step_displacements(const std::vector<Eigen::Vector2d>& steps);

}  // namespace occ::model
