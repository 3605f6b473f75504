// occ forecast --method token-shift | occllama: the forecasts that need the
// model, written through analysis/forecast_runner.h into the same forecast folder as copy and
// warp. `occ forecast` (app/cmd_forecast.cpp) hands these methods to the plugin with its common
// options first and the method's own after them.
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "analysis/forecast_runner.h"
#include "app/commands.h"
#include "app/model_commands/world_model_run.h"
#include "app/progress.h"
#include "model/token_shift.h"
#include "model/tokenizer.h"
#include "model/world_model_forecast.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct ModelForecastArgs {
  std::string method, data, split = "val", out, tokenizer;
  int history = 5;
  bool quiet = false;
  // occllama
  std::string weights, generation = "queries";
  RunInputs inputs;
  bool no_scene_prediction = false;
};

void run_token_shift(const ModelForecastArgs& a, const Dataset& dataset) {
  const fs::path weights =
      a.tokenizer.empty() ? model::default_tokenizer_weights() : fs::path(a.tokenizer);
  const model::SceneTokenizer tokenizer = model::SceneTokenizer::load(weights);
  ForecastManifest m;
  m.method = "token-shift";
  m.history_frames = a.history;
  const auto meta = tokenizer.metadata();
  m.notes = "last observed frame's tokens moved by the constant-velocity ego motion on the " +
            std::to_string(tokenizer.config().tokens_x()) +
            "-cell token grid (nearest, edge-clamped), decoded by " + weights.string() +
            (meta.count("step") ? " (step " + meta.at("step") + ")" : "") +
            "; trajectory: constant-velocity ego planner";
  std::fprintf(stderr, "occ forecast: token-shift on split %s of %s -> %s\n", a.split.c_str(),
               a.data.c_str(), a.out.c_str());
  // One worker: the tokenizer's intra-op threads already use every core.
  const ForecastRunStats st = run_forecaster(
      dataset, a.split, a.out, m,
      [&](const SampleRef& s, int) {
        const OccupancyGrid last =
            read_labels_npz(frame_labels_path(dataset.root, *s.scene, s.current()));
        return model::token_shift_forecast(tokenizer, *s.scene, s.frame, last, m.horizon);
      },
      1, progress_printer("forecast", a.quiet));
  std::printf("wrote %zu forecasts to %s in %.1f s (manifest %s/%s)\n", st.samples, a.out.c_str(),
              st.seconds, a.out.c_str(), kForecastManifestFile);
}

void run_occllama(const ModelForecastArgs& a, const Dataset& dataset) {
  model::WorldModelForecastOptions o;
  if (a.generation == "queries")
    o.generation = model::SceneGeneration::Queries;
  else if (a.generation == "tokens")
    o.generation = model::SceneGeneration::Tokens;
  else
    throw Error("--generation", "unknown value '" + a.generation + "' (queries or tokens)");
  o.scene_prediction = !a.no_scene_prediction;
  RunInputs in = a.inputs;
  in.tokenizer = a.tokenizer;
  in.sequences.history_frames = a.history;
  const LoadedWorldModel m = load_world_model_run(dataset, a.data, a.weights, in);
  o.text = m.run.text.get();
  ForecastManifest manifest;
  manifest.method = "occllama";
  manifest.history_frames = m.run.data->options().history_frames;  // the weights' own
  manifest.horizon = m.run.data->options().future_frames;
  manifest.notes =
      "OccLLaMA world model " + m.weights.string() + " (step " + m.step + "), scenes by " +
      a.generation + (o.scene_prediction ? "" : ", trajectory planned without scene prediction") +
      ", decoded by " + (a.tokenizer.empty() ? std::string("the shipped tokenizer") : a.tokenizer);
  std::fprintf(stderr, "occ forecast: occllama on split %s of %s -> %s\n", a.split.c_str(),
               a.data.c_str(), a.out.c_str());
  const ForecastRunStats st = run_forecaster(
      dataset, a.split, a.out, manifest,
      [&](const SampleRef& s, int) {
        return model::world_model_forecast(m.model, *m.run.tokenizer, *m.run.data, s, o);
      },
      1, progress_printer("forecast", a.quiet));
  std::printf("wrote %zu forecasts to %s in %.1f s (manifest %s/%s)\n", st.samples, a.out.c_str(),
              st.seconds, a.out.c_str(), kForecastManifestFile);
}

void run_model_forecast(const ModelForecastArgs& a) {
  if (a.history < 1) throw Error("--history", "must be at least 1");
  const Dataset dataset = read_dataset(a.data);
  if (a.method == "token-shift") return run_token_shift(a, dataset);
  if (a.method == "occllama") return run_occllama(a, dataset);
  throw Error("--method", "unknown model method '" + a.method + "' (token-shift or occllama)");
}

}  // namespace

void add_model_forecast_command(CLI::App& app) {
  auto args = std::make_shared<ModelForecastArgs>();
  CLI::App* cmd = app.add_subcommand(
      "forecast",
      "Model forecasts (token-shift) for every sample of a split, as a forecast folder");
  cmd->add_option("--method", args->method, "token-shift | occllama")->required();
  cmd->add_option("--data", args->data, "dataset root (holds occ_infos.json and gts/)")->required();
  cmd->add_option("--split", args->split, "split to forecast")->capture_default_str();
  cmd->add_option("--out,-o", args->out, "forecast folder to write")->required();
  cmd->add_option("--history", args->history, "observed frames incl. the current one (2 s = 5)")
      ->capture_default_str();
  cmd->add_option("--tokenizer", args->tokenizer,
                  "tokenizer weights [default: model/weights/tokenizer-default.safetensors]");
  cmd->add_option("--weights,-w", args->weights,
                  "occllama: world-model weights (a run's world_model.safetensors; its folder "
                  "holds actions.json "
                  "and text.model)");
  cmd->add_option("--generation", args->generation,
                  "occllama: queries (one pass per scene) | tokens")
      ->capture_default_str();
  cmd->add_flag("--no-scene-prediction", args->no_scene_prediction,
                "occllama: plan from the planning prompt, without alternating scene predictions");
  cmd->add_option("--tokens", args->inputs.tokens,
                  "occllama: token cache of the dataset [DATA/tokens]");
  cmd->add_option("--actions", args->inputs.actions, "occllama: action bins [beside the weights]");
  cmd->add_option("--text-tokenizer", args->inputs.text_tokenizer,
                  "occllama: text tokenizer [beside the weights]");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line");
  cmd->callback([args] { run_model_forecast(*args); });
}

}  // namespace occ::app
