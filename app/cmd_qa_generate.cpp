// occ qa-generate: NuScenes-QA questions for every frame of a dataset, from its scene graphs,
// balanced per type, with the majority-answer baselines (docs/LANGUAGE.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "language/qa_generate.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct QaGenerateArgs {
  std::string dataset, out = "qa.json";
  language::QaGenerateOptions options;
  bool quiet = false;
};

void print_stats(const language::QaStats& s) {
  const size_t total = s.total();
  std::printf("%zu questions over %zu frames (%.2f per frame; %zu before balancing)\n", total,
              s.frames, s.frames ? double(total) / double(s.frames) : 0.0, s.before_balancing);
  std::printf("  %-11s %6s %6s %6s  %-22s %s\n", "type", "H0", "H1", "all", "majority answer",
              "baseline");
  for (int t = 0; t < kNumQaTypes; ++t) {
    const QaType type = QaType(t);
    const size_t n = s.type_total(type);
    const std::string majority = n ? "\"" + s.majority_answer(type) + "\"" : "-";
    std::printf("  %-11s %6zu %6zu %6zu  %-22s %5.1f %%\n", std::string(qa_type_name(type)).c_str(),
                s.by_hop[size_t(t)][0], s.by_hop[size_t(t)][1], n, majority.c_str(),
                n ? 100 * s.majority_baseline(type) : 0.0);
  }
  if (total) std::printf("  overall majority baseline %.1f %%\n", 100 * s.majority_baseline());
  if (s.unknown_statuses)
    std::printf("  %zu agents in view have no status: status filters and questions skip them\n",
                s.unknown_statuses);
  if (s.derived_statuses)
    std::printf(
        "  %zu agents in view have a status derived from class and velocity (infos without "
        "attributes, docs/DATA.md): status questions about them follow that rule\n",
        s.derived_statuses);
  if (s.impossible_statuses)
    std::printf("  %zu agents have a status impossible for their class: treated as unknown\n",
                s.impossible_statuses);
}

void run_qa_generate(const QaGenerateArgs& a) {
  const Dataset d = read_dataset(a.dataset);
  const std::string where = (fs::path(a.dataset) / kDatasetInfoFile).string();
  const language::QaSet set = language::generate_questions(d, a.options, where);
  if (set.questions.empty())
    throw Error(where, "no question could be asked (no agents in view in the chosen splits?)");
  language::write_questions(a.out, set, a.options);
  if (!a.quiet) print_stats(set.stats);
  std::printf("Wrote %s\n", a.out.c_str());
}

}  // namespace

void add_qa_generate_command(CLI::App& app) {
  auto args = std::make_shared<QaGenerateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "qa-generate",
      "NuScenes-QA questions (exist, count, object, status, comparison; zero- and one-hop) for "
      "every frame of a dataset, from its scene graph: the ego (\"me\") and the agents whose box "
      "centre lies in the occupancy grid.");
  cmd->footer(
      "Relations (front, front left, back left, back, back right, front right) are 60-degree "
      "sectors of the direction between two box centres, measured from the ego's heading. A "
      "referent (\"the X\") must match exactly one object; impossible class/status pairs (moving "
      "traffic cones, parked pedestrians) are never asked; infos without nuScenes attributes get "
      "statuses derived from class and velocity (docs/DATA.md; counted in the report), and "
      "agents with no status at all are left out of every status-based question. Answers come "
      "from the 30-word NuScenes-QA vocabulary (counts up to 10).\n\n"
      "Balancing: within each split and type, no answer keeps more than its share of the "
      "questions (exist and comparison 50 %, i.e. yes/no balanced; count 25 %; object 35 %; "
      "status 40 %; or one in k when only k < 1/share answers occur); the questions of "
      "over-represented answers are dropped at random (by the seed). The report gives the "
      "majority-answer baseline per type and overall.\n\n"
      "Output (read by occ eval --qa): {\"questions\": [{sample_token, question, answer, "
      "template_type, num_hop, split, scene, program}], \"generator\": {...}}; \"program\" is "
      "the question's structured form (type, hop, target filter, relation, referent, other, "
      "attribute). Same dataset and seed, same file. See docs/LANGUAGE.md.");
  cmd->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json)")->required();
  cmd->add_option("--out,-o", args->out, "Questions JSON to write (atomically)")
      ->capture_default_str();
  cmd->add_option("--split", args->options.splits,
                  "Split(s) to generate for (repeatable; default: every split)");
  cmd->add_option("--seed", args->options.seed, "Seed of the programs, phrasings and balancing")
      ->capture_default_str();
  cmd->add_option("--per-frame,-k", args->options.per_frame,
                  "Questions picked per frame before balancing, spread over the types")
      ->capture_default_str();
  cmd->add_option("--attempts", args->options.attempts, "Random programs tried per frame and type")
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "Print only the output path");
  cmd->callback([args] { run_qa_generate(*args); });
}

}  // namespace occ::app
