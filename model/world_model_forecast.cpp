#include "model/world_model_forecast.h"

#include "language/instructions.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::model {

namespace {
// One action step from the model: an x bin, then a y bin, each from its own id range.
Eigen::Vector2d generate_step(Generation& g, const WorldModelData& data, Sampler& sampler,
                              const std::string& where) {
  const language::Vocabulary& v = data.vocabulary();
  const int n = v.action_bins_per_axis(), b = v.action_begin();
  const std::vector<int32_t> x = g.generate(1, {}, sampler, b, b + n);
  const std::vector<int32_t> y = g.generate(1, {}, sampler, b + n, b + 2 * n);
  return language::decode_waypoints(data.action_bins(),
                                    {v.action_local(x.at(0)), v.action_local(y.at(0))}, where)
      .at(0);
}

Trajectory chained(const std::vector<Eigen::Vector2d>& steps) {
  Trajectory t;
  t.points = chain_step_displacements(steps);
  t.valid.assign(t.points.size(), true);
  return t;
}
}  // namespace

Trajectory plan_without_scenes(const WorldModel& model, const WorldModelData& data,
                               const language::TextCodec& text, const SampleRef& s,
                               const SamplingOptions& sampling) {
  const language::InstructionTemplates& t = language::instruction_templates();
  Sampler sampler(sampling);
  Generation g = model.start(data.plan_prompt(s, text.encode(t.plan.at(0))));
  g.feed({data.vocabulary().special(language::Special::Act)});
  std::vector<Eigen::Vector2d> steps;
  for (int k = 0; k < data.options().future_frames; ++k)
    steps.push_back(generate_step(g, data, sampler, s.label()));
  return chained(steps);
}

std::string answer_question(const WorldModel& model, const WorldModelData& data,
                            const language::TextCodec& text, const Scene& scene, int frame,
                            const std::string& question, int max_tokens) {
  const language::InstructionTemplates& t = language::instruction_templates();
  const language::Vocabulary& v = data.vocabulary();
  Sampler sampler;
  Generation g =
      model.start(data.qa_prompt(scene, frame, text.encode(t.qa.at(0) + " " + question)));
  std::vector<int32_t> ids = g.generate(max_tokens, {v.eos()}, sampler, 0, v.text_size());
  if (!ids.empty() && ids.back() == v.eos()) ids.pop_back();
  return text.decode(std::vector<int>(ids.begin(), ids.end()));
}

GeneratedFuture generate_future(const WorldModel& model, const WorldModelData& data,
                                const SampleRef& s, const WorldModelForecastOptions& o) {
  using language::Special;
  const language::Vocabulary& v = data.vocabulary();
  const int horizon = data.options().future_frames;
  const WorldModelConfig& config = model.config();
  Sampler sampler(o.sampling);
  // The prompt ends with the current frame's "<act>": the model plans that step first.
  Generation g = model.start(data.forecast_prompt(s));
  GeneratedFuture out;
  std::vector<Eigen::Vector2d> steps;
  for (int t = 0; t < horizon; ++t) {
    steps.push_back(generate_step(g, data, sampler, s.label()));
    g.feed({v.special(Special::ActEnd), v.special(Special::Occ)});
    const std::vector<int32_t> codes = g.predict_scene(o.generation, sampler);
    TokenGrid grid;
    grid.height = config.scene_tokens_x;
    grid.width = config.scene_tokens_y;
    grid.codes = codes;
    out.scenes.push_back(std::move(grid));
    g.feed({v.special(Special::OccEnd)});
    if (t + 1 < horizon) g.feed({v.special(Special::Act)});
  }
  out.trajectory = chained(steps);
  return out;
}

Forecast world_model_forecast(const WorldModel& model, const SceneTokenizer& tokenizer,
                              const WorldModelData& data, const SampleRef& s,
                              const WorldModelForecastOptions& o) {
  GeneratedFuture future = generate_future(model, data, s, o);
  Forecast f;
  f.scene = s.scene->name;
  f.token = s.current().token;
  std::vector<const TokenGrid*> ptrs;
  for (const TokenGrid& g : future.scenes) ptrs.push_back(&g);
  f.steps = tokenizer.decode(ptrs);
  f.ego_trajectory = std::move(future.trajectory);
  if (!o.scene_prediction) {
    if (!o.text)
      throw Error("world model forecast",
                  "planning without scene prediction needs the text tokenizer");
    f.ego_trajectory = plan_without_scenes(model, data, *o.text, s, o.sampling);
  }
  return f;
}

OccupancyMetrics score_forecasts(const WorldModel& model, const SceneTokenizer& tokenizer,
                                 const WorldModelData& data, const std::vector<SampleRef>& samples,
                                 const WorldModelForecastOptions& o) {
  const int horizon = data.options().future_frames;
  OccupancyMetrics metrics(horizon, MetricConvention::OccWorld);
  const std::string& root = data.dataset().root;
  for (const SampleRef& s : samples) {
    const Forecast f = world_model_forecast(model, tokenizer, data, s, o);
    for (int t = 0; t < horizon; ++t) {
      const Frame& future = s.scene->frames.at(size_t(s.frame + t + 1));
      metrics.add(t, f.steps[size_t(t)], read_labels_npz(frame_labels_path(root, *s.scene, future)),
                  s.label());
    }
  }
  return metrics;
}

}  // namespace occ::model
