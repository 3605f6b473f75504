// occ forecast --method token-shift (and the world model's method): the forecasts that need the
// model, written through analysis/forecast_runner.h into the same forecast folder as copy and
// warp. `occ forecast` (app/cmd_forecast.cpp) hands these methods to the plugin with its common
// options first and the method's own after them.
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "analysis/forecast_runner.h"
#include "app/commands.h"
#include "app/progress.h"
#include "model/token_shift.h"
#include "model/tokenizer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct ModelForecastArgs {
  std::string method, data, split = "val", out, tokenizer;
  int history = 5;
  bool quiet = false;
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

void run_model_forecast(const ModelForecastArgs& a) {
  if (a.history < 1) throw Error("--history", "must be at least 1");
  const Dataset dataset = read_dataset(a.data);
  if (a.method == "token-shift") return run_token_shift(a, dataset);
  throw Error("--method", "unknown model method '" + a.method + "' (token-shift)");
}

}  // namespace

void add_model_forecast_command(CLI::App& app) {
  auto args = std::make_shared<ModelForecastArgs>();
  CLI::App* cmd = app.add_subcommand(
      "forecast",
      "Model forecasts (token-shift) for every sample of a split, as a forecast folder");
  cmd->add_option("--method", args->method, "token-shift")->required();
  cmd->add_option("--data", args->data, "dataset root (holds occ_infos.json and gts/)")->required();
  cmd->add_option("--split", args->split, "split to forecast")->capture_default_str();
  cmd->add_option("--out,-o", args->out, "forecast folder to write")->required();
  cmd->add_option("--history", args->history, "observed frames incl. the current one (2 s = 5)")
      ->capture_default_str();
  cmd->add_option("--tokenizer", args->tokenizer,
                  "tokenizer weights [default: model/weights/tokenizer-default.safetensors]");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line");
  cmd->callback([args] { run_model_forecast(*args); });
}

}  // namespace occ::app
