// occ answer (a question file -> answers.json for `occ eval --qa`) and occ ask (one question
// about one frame): the world model answers from the frame's scene tokens (stage 3's QA prompt).
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "analysis/parallel.h"
#include "analysis/qa_metrics.h"
#include "app/commands.h"
#include "app/model_commands/world_model_run.h"
#include "app/progress.h"
#include "model/world_model_forecast.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct AnswerArgs {
  std::string data, questions, out, weights, sample, question, tokenizer;
  RunInputs inputs;
  int max_tokens = 48;
  bool quiet = false;
};

void add_common(CLI::App* cmd, AnswerArgs& a) {
  cmd->add_option("--weights,-w", a.weights,
                  "World-model weights (a stage-3 run's world_model.safetensors; its folder holds "
                  "actions.json and "
                  "text.model)")
      ->required();
  cmd->add_option("--tokens", a.inputs.tokens, "Token cache of the dataset [DATA/tokens]");
  cmd->add_option("--actions", a.inputs.actions, "Action bins [beside the weights]");
  cmd->add_option("--text-tokenizer", a.inputs.text_tokenizer,
                  "Text tokenizer [beside the weights]");
  cmd->add_option("--tokenizer", a.tokenizer,
                  "Scene tokenizer the cache was made with [the shipped one]");
  cmd->add_option("--max-tokens", a.max_tokens, "Longest answer in text tokens")
      ->capture_default_str();
}

void run_answer(const AnswerArgs& a) {
  const Dataset dataset = read_dataset(a.data);
  RunInputs in = a.inputs;
  in.tokenizer = a.tokenizer;
  const LoadedWorldModel m = load_world_model_run(dataset, a.data, a.weights, in);
  std::map<std::string, std::pair<const Scene*, int>> frames;
  for (const Scene& s : dataset.scenes)
    for (size_t f = 0; f < s.frames.size(); ++f) frames[s.frames[f].token] = {&s, int(f)};
  const std::vector<QaQuestion> questions = read_qa_questions(a.questions);
  if (questions.empty()) throw Error(a.questions, "holds no questions");
  ProgressCounter progress(progress_printer("answer", a.quiet), questions.size());
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (size_t i = 0; i < questions.size(); ++i) {
    const QaQuestion& q = questions[i];
    const auto it = frames.find(q.sample_token);
    if (it == frames.end())
      throw Error(a.questions, "question " + std::to_string(i) + " is about sample " +
                                   q.sample_token + ", which is not in " + a.data);
    const std::string answer =
        model::answer_question(m.model, *m.run.data, *m.run.text, *it->second.first,
                               it->second.second, q.question, a.max_tokens);
    list.push_back(
        {{"sample_token", q.sample_token}, {"question", q.question}, {"answer", answer}});
    progress.tick(q.sample_token);
  }
  nlohmann::ordered_json j;
  j["model"] = m.weights.string();
  j["step"] = m.step;
  j["predictions"] = std::move(list);
  write_text_atomic(a.out, j.dump(2) + "\n");
  std::printf("answered %zu questions -> %s\n", questions.size(), a.out.c_str());
}

// DATASET:SCENE:FRAME (a frame index or sample token), as occ render takes.
void run_ask(const AnswerArgs& a) {
  const size_t c2 = a.sample.rfind(':');
  const size_t c1 =
      c2 == std::string::npos || c2 == 0 ? std::string::npos : a.sample.rfind(':', c2 - 1);
  if (c1 == std::string::npos)
    throw Error(a.sample, "expected DATASET_DIR:SCENE:FRAME (index or sample token)");
  const std::string root = a.sample.substr(0, c1),
                    scene_name = a.sample.substr(c1 + 1, c2 - c1 - 1),
                    key = a.sample.substr(c2 + 1);
  const Dataset dataset = read_dataset(root);
  const Scene* scene = dataset.find_scene(scene_name);
  if (!scene) throw Error(root, "dataset has no scene '" + scene_name + "'");
  int frame = -1;
  for (size_t f = 0; f < scene->frames.size(); ++f)
    if (scene->frames[f].token == key) frame = int(f);
  if (frame < 0 && !key.empty() && key.find_first_not_of("0123456789") == std::string::npos &&
      std::stoul(key) < scene->frames.size())
    frame = int(std::stoul(key));
  if (frame < 0) throw Error(root, "scene '" + scene_name + "' has no frame '" + key + "'");
  RunInputs in = a.inputs;
  in.tokenizer = a.tokenizer;
  const LoadedWorldModel m = load_world_model_run(dataset, root, a.weights, in);
  std::printf("%s\n", model::answer_question(m.model, *m.run.data, *m.run.text, *scene, frame,
                                             a.question, a.max_tokens)
                          .c_str());
}

}  // namespace

void add_answer_commands(CLI::App& app) {
  auto args = std::make_shared<AnswerArgs>();
  CLI::App* answer = app.add_subcommand(
      "answer",
      "Answer a question file (occ qa-generate's qa.json) with the world model -> answers.json");
  answer->add_option("--data", args->data, "Dataset root the questions are about")->required();
  answer->add_option("--questions", args->questions, "Questions (qa.json)")->required();
  answer->add_option("--out,-o", args->out, "answers.json to write (for occ eval --qa)")
      ->required();
  add_common(answer, *args);
  answer->add_flag("--quiet,-q", args->quiet, "No progress line");
  answer->callback([args] { run_answer(*args); });

  auto ask_args = std::make_shared<AnswerArgs>();
  CLI::App* ask = app.add_subcommand("ask", "Ask the world model one question about one frame");
  ask->add_option("sample", ask_args->sample,
                  "DATASET_DIR:SCENE:FRAME (frame index or sample token)")
      ->required();
  ask->add_option("question", ask_args->question, "The question, in the words of occ qa-generate")
      ->required();
  add_common(ask, *ask_args);
  ask->callback([ask_args] { run_ask(*ask_args); });
}

}  // namespace occ::app
