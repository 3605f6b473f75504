#include "app/model_commands/world_model_run.h"

#include <map>
#include <random>

#include "analysis/qa_metrics.h"
#include "language/actions.h"
#include "language/instructions.h"
#include "language/text_tokenizer_process.h"
#include "model/token_io.h"
#include "model/tokenizer_config.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::app {
namespace fs = std::filesystem;

void add_run_input_options(CLI::App& cmd, RunInputs& in) {
  cmd.add_option("--tokens", in.tokens,
                 "Token cache of the dataset (occ tokenize DATASET -o DIR) [DATASET/tokens]");
  cmd.add_option("--actions", in.actions,
                 "Action bins (occ actions fit) [the run folder's actions.json]");
  cmd.add_option("--text-tokenizer", in.text_tokenizer,
                 "SentencePiece model (occ train text-tokenizer) [the run folder's text.model]");
  cmd.add_option("--tokenizer", in.tokenizer,
                 "Scene tokenizer weights the token cache was made with "
                 "[model/weights/tokenizer-default.safetensors]");
}

namespace {

// A flag's file, else the run folder's copy; with `create`, the flag's file is copied there.
fs::path resolve_input(const std::string& flag_value, const fs::path& run, const char* name,
                       const char* flag, bool create) {
  const fs::path copy = run / name;
  if (flag_value.empty()) {
    if (!copy.empty() && fs::exists(copy)) return copy;
    throw Error(run.string(), std::string("has no ") + name + "; give " + flag);
  }
  const fs::path given = flag_value;
  if (create && !run.empty()) {
    const std::string bytes = read_file(given);
    if (fs::exists(copy)) {
      if (read_file(copy) != bytes)
        throw Error(given.string(), std::string("differs from the run's ") + copy.string() +
                                        " (the run was trained with that one)");
    } else {
      write_file_atomic(copy, bytes.data(), bytes.size());
    }
  }
  return given;
}

}  // namespace

RunData open_run_data(const Dataset& dataset, const fs::path& root, const RunInputs& in,
                      const fs::path& run, bool create) {
  RunData r;
  const fs::path tokenizer =
      in.tokenizer.empty() ? model::default_tokenizer_weights() : fs::path(in.tokenizer);
  r.tokenizer = std::make_unique<model::SceneTokenizer>(model::SceneTokenizer::load(tokenizer));
  const fs::path tokens = in.tokens.empty() ? root / "tokens" : fs::path(in.tokens);
  model::TokenCache cache = model::read_token_cache(tokens);
  const auto& meta = r.tokenizer->metadata();
  const std::string step = meta.count("step") ? meta.at("step") : "";
  if (cache.codebook_size != r.tokenizer->codebook_size() ||
      (!step.empty() && cache.tokenizer_step != step))
    throw Error(tokens.string(), "was made by another tokenizer (codebook " +
                                     std::to_string(cache.codebook_size) + ", step " +
                                     cache.tokenizer_step + ") than " + tokenizer.string() +
                                     " (codebook " + std::to_string(r.tokenizer->codebook_size()) +
                                     ", step " + step + "); run occ tokenize again");
  const fs::path actions = resolve_input(in.actions, run, "actions.json", "--actions", create);
  const fs::path text =
      resolve_input(in.text_tokenizer, run, "text.model", "--text-tokenizer", create);
  language::ActionBins bins = language::read_action_bins(actions);
  // SentencePiece cannot live in this (torch) process: occ-text-tokenizer serves it.
  r.text = language::TextTokenizerProcess::start(text);
  language::SceneVocabularyInfo scene;
  scene.codebook_size = cache.codebook_size;
  scene.height = cache.height;
  scene.width = cache.width;
  scene.tokenizer_step = cache.tokenizer_step;
  language::Vocabulary vocabulary = language::Vocabulary::create(r.text->info(), scene, bins);
  r.data =
      std::make_unique<model::WorldModelData>(dataset, std::move(cache), tokens.string(),
                                              std::move(vocabulary), std::move(bins), in.sequences);
  return r;
}

LoadedWorldModel load_world_model_run(const Dataset& dataset, const fs::path& root,
                                      const std::string& weights, const RunInputs& inputs) {
  if (weights.empty()) throw Error("occllama", "give --weights (a run's world_model.safetensors)");
  const fs::path w = weights;
  model::WorldModel m = model::WorldModel::load(w);
  // The sequences are laid out as in training: the weights say how many frames.
  RunInputs in = inputs;
  for (auto [key, value] : {std::pair{"history_frames", &in.sequences.history_frames},
                            std::pair{"future_frames", &in.sequences.future_frames}}) {
    const auto it = m.metadata().find(key);
    if (it != m.metadata().end()) *value = std::stoi(it->second);
  }
  RunData run = open_run_data(dataset, root, in, w.parent_path(), /*create=*/false);
  const language::Vocabulary trained =
      language::Vocabulary::from_metadata(m.metadata(), w.string());
  if (trained != run.data->vocabulary())
    throw Error(
        w.string(),
        "was trained with another vocabulary than this data's (text tokenizer, token cache or "
        "action bins differ)");
  const auto it = m.metadata().find("step");
  const std::string step = it == m.metadata().end() ? "?" : it->second;
  return LoadedWorldModel{std::move(run), std::move(m), w, step};
}

std::vector<model::InstructionItem> instruction_examples(const model::WorldModelData& data,
                                                         const language::TextCodec& text,
                                                         const std::string& questions,
                                                         const std::string& split, uint64_t seed) {
  const language::InstructionTemplates& t = language::instruction_templates();
  std::mt19937_64 rng(seed);
  auto pick = [&](const std::vector<std::string>& v) -> const std::string& {
    return v.at(rng() % v.size());
  };
  std::vector<model::InstructionItem> out;
  // Planning prompts: one per world-model sample.
  for (const SampleRef& s : data.samples(split))
    out.push_back({data.plan_example(s, text.encode(pick(t.plan)))});
  if (questions.empty()) return out;
  // QA: questions on frames of this split.
  std::map<std::string, std::pair<const Scene*, int>> frames;
  for (const Scene* scene : data.dataset().split(split))
    for (size_t f = 0; f < scene->frames.size(); ++f)
      frames[scene->frames[f].token] = {scene, int(f)};
  for (const QaQuestion& q : read_qa_questions(questions)) {
    auto it = frames.find(q.sample_token);
    if (it == frames.end()) continue;
    const std::vector<int> prompt = text.encode(pick(t.qa) + " " + q.question);
    out.push_back(
        {data.qa_example(*it->second.first, it->second.second, prompt, text.encode(q.answer))});
  }
  return out;
}

}  // namespace occ::app
