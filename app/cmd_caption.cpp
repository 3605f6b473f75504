// occ caption: one caption per frame. --truth describes the ground truth (positions, classes,
// statuses, future motion, road layout, the ego's command); captions by the world model will
// come through the same command once it exists.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "language/captions.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct CaptionArgs {
  std::string dataset, out;
  std::vector<std::string> splits;
  bool truth = false, no_layout = false, quiet = false;
  language::CaptionOptions options;
};

void run_caption(const CaptionArgs& a) {
  if (!a.truth)
    throw Error("occ caption",
                "captions predicted from scene tokens need the OccLLaMA world model, which this "
                "build does not have yet; pass --truth for ground-truth captions");
  const Dataset d = read_dataset(a.dataset);
  const std::string where = (fs::path(a.dataset) / kDatasetInfoFile).string();
  const auto captions =
      language::caption_dataset(d, a.dataset, a.splits, !a.no_layout, a.options, where);
  language::write_captions_jsonl(a.out, captions);
  if (!a.quiet && !captions.empty())
    std::printf("e.g. %s: %s\n", captions.front().sample_token.c_str(),
                captions.front().text.c_str());
  std::printf("Wrote %zu captions to %s\n", captions.size(), a.out.c_str());
}

}  // namespace

void add_caption_command(CLI::App& app) {
  auto args = std::make_shared<CaptionArgs>();
  CLI::App* cmd = app.add_subcommand(
      "caption",
      "One caption per frame: with --truth from the ground truth (the ego's speed and command, "
      "the road layout from the occupancy, the objects in view grouped by class, status and "
      "sector with distance and future motion); the paper's scene-caption set.");
  cmd->footer(
      "Output: JSON lines {sample_token, scene, split, caption, template}. Several phrasings, "
      "the same for a seed. Without --truth the captions would come from the world model, "
      "which is not built yet: the command says so and stops. See docs/LANGUAGE.md.");
  cmd->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json and gts/)")
      ->required();
  cmd->add_option("--out,-o", args->out, "captions.jsonl to write (atomically)")->required();
  cmd->add_flag("--truth", args->truth, "Caption the ground truth");
  cmd->add_option("--split", args->splits, "Split(s) to caption (repeatable; default: all)");
  cmd->add_option("--seed", args->options.seed, "Seed of the phrasings")->capture_default_str();
  cmd->add_option("--max-groups", args->options.max_groups,
                  "Object groups (class, status, sector) described per frame, nearest first")
      ->capture_default_str();
  cmd->add_flag("--no-layout", args->no_layout,
                "Leave the road layout out (it reads every frame's labels.npz)");
  cmd->add_flag("--quiet,-q", args->quiet, "Print only the output path");
  cmd->callback([args] { run_caption(*args); });
}

}  // namespace occ::app
