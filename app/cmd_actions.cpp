// occ actions fit: fits the action vocabulary's per-axis bins on a split's ego futures and
// reports the encode -> decode round-trip error (docs/LANGUAGE.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "language/actions.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct ActionsFitArgs {
  std::string dataset, split = "train", out;
  std::string check_split = "val";
  int bins = language::kDefaultActionBins;
};

void print_round_trip(const char* label, const std::string& split,
                      const language::ActionRoundTrip& r) {
  std::printf(
      "  %-5s %-8s %6zu trajectories  mean %.4f / %.4f / %.4f m  max %.4f / %.4f / %.4f m"
      "  clamped %zu\n",
      label, split.c_str(), r.trajectories, r.mean[0], r.mean[1], r.mean[2], r.max[0], r.max[1],
      r.max[2], r.clamped);
}

void run_actions_fit(const ActionsFitArgs& a) {
  const Dataset d = read_dataset(a.dataset);
  const std::string where = (fs::path(a.dataset) / kDatasetInfoFile).string();
  const auto offsets = language::ego_step_offsets(d, a.split, where);
  language::ActionBins bins = language::fit_action_bins(offsets, a.bins, where);
  bins.dataset = fs::absolute(a.dataset).lexically_normal().string();
  bins.split = a.split;
  // Measured before writing: a fit that cannot encode its own split is never written.
  const language::ActionRoundTrip fit = language::measure_round_trip(bins, d, a.split, where);
  language::write_action_bins(a.out, bins);
  std::printf("Action bins: %d per axis (%d action tokens) from %zu displacements of split %s\n",
              bins.bins_per_axis(), bins.token_count(), bins.samples, a.split.c_str());
  std::printf("  x (forward) [%.3f, %.3f] m, y (left) [%.3f, %.3f] m per 0.5 s step\n", bins.x_min,
              bins.x_max, bins.y_min, bins.y_max);
  std::printf("Round trip, L2 of cumulative waypoints at 1 / 2 / 3 s:\n");
  print_round_trip("fit", a.split, fit);
  if (!a.check_split.empty() && a.check_split != a.split && d.splits.count(a.check_split) &&
      !d.splits.at(a.check_split).empty())
    print_round_trip("check", a.check_split,
                     language::measure_round_trip(bins, d, a.check_split, where));
  std::printf("Wrote %s (fingerprint %s)\n", a.out.c_str(), bins.fingerprint().c_str());
}

}  // namespace

void add_actions_command(CLI::App& app) {
  CLI::App* actions = app.add_subcommand("actions", "The action vocabulary: fit waypoint bins");
  actions->require_subcommand(1);
  auto args = std::make_shared<ActionsFitArgs>();
  CLI::App* fit = actions->add_subcommand(
      "fit",
      "Fit N bins per axis on the per-step displacements (dx forward, dy left, ego frame) of a "
      "split's ego futures (1-D k-means: nearest-bin optimal), write actions.json and report the "
      "encode/decode round-trip error at 1/2/3 s. Waypoints encode with error feedback, so every "
      "decoded waypoint is within half a bin of the truth.");
  fit->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json)")->required();
  fit->add_option("--out,-o", args->out, "actions.json to write (atomically)")->required();
  fit->add_option("--split", args->split, "Split to fit on")->capture_default_str();
  fit->add_option("--bins", args->bins, "Bins per axis (N); 2N action tokens")
      ->capture_default_str();
  fit->add_option("--check-split", args->check_split,
                  "Also report the round trip on this split when it exists (\"\" = no)")
      ->capture_default_str();
  fit->callback([args] { run_actions_fit(*args); });
}

}  // namespace occ::app
