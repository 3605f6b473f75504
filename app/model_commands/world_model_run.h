// What the world model's commands (occ train world-model, occ forecast --method occllama, occ
// answer, occ ask) need besides the network: the token cache, the action bins, the text
// tokenizer, the scene tokenizer, and the unified vocabulary built from them. A training run
// copies its action bins and text tokenizer into the run folder, so the run's weights find
// them there later without flags.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "language/text_codec.h"
#include "model/tokenizer.h"
#include "model/train_world_model.h"
#include "model/world_model.h"
#include "model/world_model_data.h"
#include "scenes/scene.h"

namespace occ::app {

struct RunInputs {
  std::string tokens;          // token cache folder [DATASET/tokens]
  std::string actions;         // actions.json [RUN/actions.json]
  std::string text_tokenizer;  // SentencePiece model [RUN/text.model]
  std::string tokenizer;       // scene tokenizer weights [the shipped ones]
  model::SequenceOptions sequences;
};
void add_run_input_options(CLI::App& cmd, RunInputs& inputs);

struct RunData {
  std::unique_ptr<model::SceneTokenizer> tokenizer;
  std::unique_ptr<language::TextCodec> text;
  std::unique_ptr<model::WorldModelData> data;
};

// Resolves every input (a flag, else the run folder's copy, else an error saying which flag is
// missing), checks them against each other (the token cache against the scene tokenizer) and
// builds the vocabulary. With `create`, given files are copied into `run` (actions.json,
// text.model); a copy that differs from a given file is an error (the run was trained on
// another one).
RunData open_run_data(const Dataset& dataset, const std::filesystem::path& root,
                      const RunInputs& inputs, const std::filesystem::path& run, bool create);

// A trained world model with what its commands need: the run data resolved beside the weights
// (actions.json, text.model) unless flags say otherwise. The weights' vocabulary must be the
// data's, else an occ::Error names the weights file.
struct LoadedWorldModel {
  RunData run;
  model::WorldModel model;
  std::filesystem::path weights;
  std::string step;
};
LoadedWorldModel load_world_model_run(const Dataset& dataset, const std::filesystem::path& root,
                                      const std::string& weights, const RunInputs& inputs);

// Stage 3's examples from a split: the QA questions of `questions` (occ qa-generate's file) on
// that split's samples, and a planning prompt per world-model sample.
std::vector<model::InstructionItem> instruction_examples(const model::WorldModelData& data,
                                                         const language::TextCodec& text,
                                                         const std::string& questions,
                                                         const std::string& split, uint64_t seed);

}  // namespace occ::app
