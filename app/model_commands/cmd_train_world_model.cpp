// occ train world-model: stage 2 (--stage pretrain: all parameters on the world-model and
// scene-caption objectives) and stage 3 (--stage instruct --from RUN: LoRA adapters) of the
// paper's training scheme, on a dataset, its token cache, action bins and text tokenizer
// (docs/MODEL.md, "World model: sequences and training").
#include <cstdio>
#include <filesystem>
#include <string>
#include <tuple>
#include <utility>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/model_commands/train_console.h"
#include "app/model_commands/world_model_run.h"
#include "language/captions.h"
#include "model/safetensors.h"
#include "model/train_world_model.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct TrainWorldModelArgs {
  std::string dataset, stage = "pretrain";
  RunInputs inputs;
  std::string train_split = "train", val_split = "val";
  std::string questions;  // stage 3: occ qa-generate's file
  model::TrainWorldModelOptions options;
  std::string lora_targets = "q_proj,v_proj";
  bool quiet = false;
  bool history_given = false, future_given = false;
};

std::string percent_list(const std::vector<double>& v) {
  std::string s;
  char buf[16];
  for (double x : v) {
    std::snprintf(buf, sizeof buf, "%s%.1f", s.empty() ? "" : " / ", 100 * x);
    s += buf;
  }
  return s;
}

void run_train_world_model(TrainWorldModelArgs& a) {
  model::TrainWorldModelOptions& o = a.options;
  if (a.stage == "pretrain")
    o.stage = model::WorldModelStage::Pretrain;
  else if (a.stage == "instruct")
    o.stage = model::WorldModelStage::Instruct;
  else
    throw Error("--stage", "unknown stage '" + a.stage + "' (pretrain or instruct)");
  o.lora.targets.clear();
  for (size_t b = 0; b <= a.lora_targets.size();) {
    const size_t e = std::min(a.lora_targets.find(',', b), a.lora_targets.size());
    if (e > b) o.lora.targets.push_back(a.lora_targets.substr(b, e - b));
    b = e + 1;
  }
  const fs::path out = o.out;
  const bool instruct = o.stage == model::WorldModelStage::Instruct;
  const fs::path marker =
      instruct ? model::lora_adapters_path(out) : model::world_model_checkpoint_path(out);
  if (!o.resume && fs::exists(marker))
    throw Error(out.string(),
                "already holds a checkpoint; pass --resume to continue it or choose another --out");

  const Dataset dataset = read_dataset(a.dataset);
  // Stage 3 takes the stage-2 run's inputs unless flags say otherwise: the vocabulary must be the
  // one the base weights were trained with.
  RunInputs inputs = a.inputs;
  if (instruct && !o.from.empty()) {
    const fs::path from_dir = fs::is_directory(o.from) ? o.from : o.from.parent_path();
    // ... and its sequence layout (history and future frames), from the base weights' metadata.
    const fs::path base =
        fs::is_directory(o.from) ? model::world_model_checkpoint_path(o.from) : o.from;
    if (fs::exists(base)) {
      const model::MappedSafeTensors st(base);
      for (auto [key, value, given] :
           {std::tuple{"history_frames", &inputs.sequences.history_frames, a.history_given},
            std::tuple{"future_frames", &inputs.sequences.future_frames, a.future_given}}) {
        const auto it = st.metadata().find(key);
        if (!given && it != st.metadata().end()) *value = std::stoi(it->second);
      }
    }
    for (auto [flag, name] : {std::pair{&inputs.actions, "actions.json"},
                              std::pair{&inputs.text_tokenizer, "text.model"}})
      if (flag->empty() && !fs::exists(out / name) && fs::exists(from_dir / name))
        *flag = (from_dir / name).string();
  }
  // The run folder keeps its inputs (actions.json, text.model), so later legs and `occ forecast
  // --weights RUN/...` need no flags to find them.
  const RunData run = open_run_data(dataset, a.dataset, inputs, out, /*create=*/true);

  model::WorldModelSources src;
  src.data = run.data.get();
  src.name = a.dataset + ":" + a.train_split;
  src.train = run.data->samples(a.train_split);
  if (!a.val_split.empty() && o.val_every > 0) src.val = run.data->samples(a.val_split);
  src.tokenizer = run.tokenizer.get();
  if (!instruct && o.caption_share > 0) {
    language::CaptionOptions copt;
    copt.seed = o.seed;
    const auto captions =
        language::caption_dataset(dataset, a.dataset, {a.train_split}, true, copt, a.dataset);
    for (const language::Caption& c : captions) {
      const Scene* scene = nullptr;
      for (const Scene& s : dataset.scenes)
        if (s.name == c.scene) scene = &s;
      if (!scene) continue;
      for (size_t f = 0; f < scene->frames.size(); ++f)
        if (scene->frames[f].token == c.sample_token)
          src.captions.push_back({scene, int(f), run.text->encode(c.text)});
    }
  }
  if (instruct)
    src.instructions =
        instruction_examples(*run.data, *run.text, a.questions, a.train_split, o.seed);

  TrainConsole console(out, a.quiet);
  model::WorldModelCallbacks cb;
  cb.on_message = [&](const std::string& m) { console.say(m); };
  cb.should_stop = [&] { return console.stop_requested(); };
  cb.on_step = [&](const model::WorldModelProgress& p) {
    char line[320];
    std::snprintf(line, sizeof line,
                  "step %d/%d  loss %.3f (scene ce %.3f acc %.1f%% | next-token ce %.3f)  lr %.2e  "
                  "%lld tokens  %.3f steps/s  %.0f tokens/s  ETA %s",
                  p.step, p.steps, p.loss, p.scene_ce, 100 * p.scene_accuracy, p.causal_ce, p.lr,
                  static_cast<long long>(p.tokens), p.steps_per_s, p.tokens_per_s,
                  format_duration(p.eta_s).c_str());
    console.progress(line, p.step, p.steps);
  };
  cb.on_validation = [&](const model::WorldModelValidation& v) {
    console.say("validation at step " + std::to_string(v.step) + " (" + std::to_string(v.samples) +
                " samples, OccWorld): forecast mIoU " + percent_list(v.miou) + "  IoU " +
                percent_list(v.iou) + " (0.5 .. 3 s)");
  };
  console.say("training world model, stage " + a.stage + ", on " + src.name + " (" +
              std::to_string(src.train.size()) + " samples, " +
              std::to_string(src.captions.size()) + " captions, " +
              std::to_string(src.instructions.size()) + " instructions), " +
              std::to_string(o.steps) + " steps of batch " + std::to_string(o.batch) + " -> " +
              out.string());
  const model::WorldModelTrainResult r = model::train_world_model(o, src, cb);
  std::printf("trained %d steps in %s (%lld parameters, %lld trained); weights: %s\n", r.steps_done,
              format_duration(r.seconds).c_str(), static_cast<long long>(r.parameters),
              static_cast<long long>(r.trainable), r.weights.string().c_str());
  if (r.validation.samples > 0)
    std::printf("last validation: forecast mIoU %s, IoU %s on %d samples\n",
                percent_list(r.validation.miou).c_str(), percent_list(r.validation.iou).c_str(),
                r.validation.samples);
}

}  // namespace

void add_train_world_model_command(CLI::App& train) {
  auto args = std::make_shared<TrainWorldModelArgs>();
  auto& o = args->options;
  CLI::App* cmd = train.add_subcommand("world-model",
                                       "Train the world model: --stage pretrain (stage 2) or "
                                       "--stage instruct --from RUN (stage 3, LoRA)");
  cmd->add_option("dataset", args->dataset, "Dataset root (holds occ_infos.json and gts/)")
      ->required();
  cmd->add_option(
         "--out,-o", o.out,
         "Run folder: checkpoint.safetensors (+ .optim), world_model.safetensors, lora.safetensors "
         "(instruct), actions.json, text.model, train.log")
      ->required();
  cmd->add_option("--stage", args->stage, "pretrain | instruct")->capture_default_str();
  cmd->add_option("--config,-c", o.config,
                  "World-model config (wm-default, wm-paper-qa, wm-paper or JSON) [wm-default]");
  add_run_input_options(*cmd, args->inputs);
  add_train_loop_options(*cmd, o, "Sequences per step (gradients accumulated one at a time)");
  cmd->add_option("--caption-share", o.caption_share,
                  "Share of batch items from the scene-caption objective")
      ->capture_default_str();
  cmd->add_option("--scene-weight", o.scene_weight,
                  "Weight of the scene-query CE against the next-token CE")
      ->capture_default_str();
  cmd->add_option("--val-samples", o.val_samples, "Held-out samples forecast at each validation")
      ->capture_default_str();
  cmd->add_option("--questions", args->questions,
                  "instruct: QA questions (occ qa-generate's qa.json)");
  cmd->add_option("--from", o.from,
                  "instruct: the stage-2 run folder (or its world_model.safetensors)");
  cmd->add_option("--lora-rank", o.lora.rank, "instruct: LoRA rank")->capture_default_str();
  cmd->add_option("--lora-alpha", o.lora.alpha, "instruct: LoRA alpha (update scale alpha / rank)")
      ->capture_default_str();
  cmd->add_option("--lora-targets", args->lora_targets,
                  "instruct: comma-separated linear layers (q_proj, k_proj, "
                  "v_proj, o_proj, gate_proj, up_proj, down_proj)")
      ->capture_default_str();
  cmd->add_option("--history", args->inputs.sequences.history_frames,
                  "Observed frames incl. the current one")
      ->capture_default_str();
  cmd->add_option("--future", args->inputs.sequences.future_frames, "Predicted frames")
      ->capture_default_str();
  cmd->add_option("--train-split", args->train_split, "Split to train on")->capture_default_str();
  cmd->add_option("--val-split", args->val_split, "Split to validate on (forecast mIoU / IoU)")
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "No progress on stderr (train.log still gets it)");
  cmd->callback([args, cmd] {
    args->history_given = cmd->count("--history") > 0;
    args->future_given = cmd->count("--future") > 0;
    run_train_world_model(*args);
  });
}

}  // namespace occ::app
