// occ forecast: baseline forecasts (copy, warp) for every sample of a split, written as a
// forecast folder (docs/DATA.md, "Forecasts on disk") that `occ eval` and `occ video` read.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "analysis/baseline_runner.h"
#include "app/commands.h"
#include "app/model_commands/model_commands.h"
#include "app/progress.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {

struct ForecastArgs {
  std::string method;
  std::string data;
  std::string split = "val";
  std::string out;
  std::string ego_motion = "cv";
  std::string agents = "cv";
  int history = 5;
  int threads = 2;
  bool quiet = false;
};

// Methods that run a model: the model-commands plugin (libtorch) forecasts them, with the common
// options plus whatever the method adds (--tokenizer, --weights, ...), passed on verbatim.
bool is_model_method(const std::string& m) {
  return m == "token-shift" || m == "occllama";
}

void run_model_forecast(const ForecastArgs& a, const std::vector<std::string>& extras) {
  std::vector<std::string> args{"occ",    "forecast", "--method",  a.method,
                                "--data", a.data,     "--split",   a.split,
                                "--out",  a.out,      "--history", std::to_string(a.history)};
  if (a.quiet) args.push_back("--quiet");
  args.insert(args.end(), extras.begin(), extras.end());
  const int status = run_model_command(std::move(args));
  if (status != 0) throw CLI::RuntimeError(status);  // the plugin has reported the error
}

void run_forecast(const ForecastArgs& a, const std::vector<std::string>& extras) {
  if (is_model_method(a.method)) return run_model_forecast(a, extras);
  if (!extras.empty())
    throw Error("occ forecast", "option '" + extras.front() + "' is not one of method " + a.method +
                                    "'s (see occ forecast --help)");
  BaselineOptions o;
  const auto method = parse_baseline_method(a.method);
  if (!method)
    throw Error("--method",
                "unknown method '" + a.method + "' (copy, warp, token-shift or occllama)");
  o.method = *method;
  const auto ego = parse_ego_motion(a.ego_motion);
  if (!ego) throw Error("--ego-motion", "unknown value '" + a.ego_motion + "' (gt or cv)");
  o.ego_motion = *ego;
  const auto agents = parse_agent_motion(a.agents);
  if (!agents) throw Error("--agents", "unknown value '" + a.agents + "' (static or cv)");
  o.agents = *agents;
  if (a.history < 1) throw Error("--history", "must be at least 1");

  const Dataset dataset = read_dataset(a.data);
  std::fprintf(stderr, "occ forecast: %s on split %s of %s -> %s\n", describe(o).c_str(),
               a.split.c_str(), a.data.c_str(), a.out.c_str());
  const BaselineRunStats st = run_baseline(dataset, a.split, a.out, o, a.history, a.threads,
                                           progress_printer("forecast", a.quiet));
  std::printf("wrote %zu forecasts to %s in %.1f s (manifest %s/%s)\n", st.samples, a.out.c_str(),
              st.seconds, a.out.c_str(), kForecastManifestFile);
}

}  // namespace

void add_forecast_command(CLI::App& app) {
  auto args = std::make_shared<ForecastArgs>();
  CLI::App* cmd = app.add_subcommand(
      "forecast",
      "Write baseline occupancy + trajectory forecasts for every sample of a split.\n"
      "A sample is a frame with (--history - 1) earlier and 6 later frames in its scene. Output:\n"
      "OUT/forecast.json and OUT/<scene>/<token>/forecast.npz (semantics (6,200,200,16) uint8,\n"
      "ego_traj (6,2) float32), see docs/DATA.md. Methods:\n"
      "  copy  repeat the last observed frame at every future step\n"
      "  warp  move the last observed frame by the ego motion into each future ego frame;\n"
      "        agents' voxels stay fixed in the world or move at their boxes' velocity\n"
      "  token-shift  encode the last observed frame, move its tokens by the constant-velocity\n"
      "        ego motion on the token grid, decode each step (--tokenizer W, default: shipped)\n"
      "copy, warp and token-shift use a constant-velocity ego planner for the trajectory.\n"
      "Model methods run in the model-commands plugin (docs/MODEL.md), which also takes\n"
      "  --tokenizer W   token-shift: tokenizer weights [default: the shipped ones]");
  cmd->add_option("--method", args->method, "copy | warp | token-shift")->required();
  cmd->add_option("--data", args->data, "dataset root (holds occ_infos.json and gts/)")->required();
  cmd->add_option("--split", args->split, "split to forecast")->capture_default_str();
  cmd->add_option("--out,-o", args->out, "forecast folder to write")->required();
  cmd->add_option("--ego-motion", args->ego_motion,
                  "warp: gt = ground-truth future poses (oracle), cv = constant velocity from the "
                  "last two poses")
      ->capture_default_str();
  cmd->add_option("--agents", args->agents,
                  "warp: static = agents fixed in the world, cv = agents move at their box "
                  "velocity")
      ->capture_default_str();
  cmd->add_option("--history", args->history, "observed frames incl. the current one (2 s = 5)")
      ->capture_default_str();
  cmd->add_option("--threads,-j", args->threads, "worker threads")->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line");
  cmd->allow_extras();  // a model method's own options go to the plugin
  cmd->callback([cmd, args] { run_forecast(*args, cmd->remaining()); });
}

}  // namespace occ::app
