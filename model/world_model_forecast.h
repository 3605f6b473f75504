// Forecasting with the world model (`occ forecast --method occllama`, and the trainer's
// validation): the sample's history as the prompt, then per future step the action tokens of the
// current step (planning) and the next scene, by scene queries (Algorithm 1) or token by token;
// the scenes decoded by the tokenizer, the actions chained into the ego trajectory.
#pragma once

#include <string>
#include <vector>

#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "language/text_codec.h"
#include "model/tokenizer.h"
#include "model/world_model.h"
#include "model/world_model_data.h"

namespace occ::model {

struct WorldModelForecastOptions {
  SceneGeneration generation = SceneGeneration::Queries;
  SamplingOptions sampling;  // greedy by default
  // Plan from the planning prompt (stage 3) instead of alternating actions with predicted scenes
  // (the paper's Ours-O-dagger row); the scenes are still predicted for the forecast. Needs the
  // text tokenizer for the prompt.
  bool scene_prediction = true;
  const language::TextCodec* text = nullptr;
};

// The generated tokens of one sample: future_frames scenes (codes in [0, K)) and as many
// waypoints (cumulative, ego frame of the current sample).
struct GeneratedFuture {
  std::vector<TokenGrid> scenes;
  Trajectory trajectory;
};

// The trajectory from the planning prompt alone: future_frames steps of action tokens after
// "<user> plan <assistant> <act>".
Trajectory plan_without_scenes(const WorldModel& model, const WorldModelData& data,
                               const language::TextCodec& text, const SampleRef& sample,
                               const SamplingOptions& sampling = {});

// A QA answer: "<occ> scene </occ> <user> qa-template question <assistant>", then text tokens
// until <eos> (at most max_tokens).
std::string answer_question(const WorldModel& model, const WorldModelData& data,
                            const language::TextCodec& text, const Scene& scene, int frame,
                            const std::string& question, int max_tokens = 48);

GeneratedFuture generate_future(const WorldModel& model, const WorldModelData& data,
                                const SampleRef& sample, const WorldModelForecastOptions& options);

// generate_future, decoded: the forecast folder's sample.
Forecast world_model_forecast(const WorldModel& model, const SceneTokenizer& tokenizer,
                              const WorldModelData& data, const SampleRef& sample,
                              const WorldModelForecastOptions& options);

// Forecast mIoU / IoU (OccWorld convention) of `samples` against their ground truth, one
// OccupancyMetrics step per future frame: the trainer's periodic validation.
OccupancyMetrics score_forecasts(const WorldModel& model, const SceneTokenizer& tokenizer,
                                 const WorldModelData& data, const std::vector<SampleRef>& samples,
                                 const WorldModelForecastOptions& options);

}  // namespace occ::model
