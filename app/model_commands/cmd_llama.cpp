// occ llama logits: the plain causal LLaMA's logits of a token list, from a Hugging Face
// checkpoint folder, so that the forward pass can be checked against other implementations
// (transformers, llama.cpp) on the same weights.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "model/world_model.h"
#include "scenes/error.h"
#include "scenes/npy.h"

namespace occ::app {
namespace {

struct LlamaLogitsArgs {
  std::string hf, tokens, out, device = "cpu", dtype = "float32";
};

std::vector<int32_t> parse_tokens(const std::string& text) {
  std::vector<int32_t> ids;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || v < 0 || v > INT32_MAX)
      throw Error("--tokens " + text,
                  "\"" + item + "\" is not a token id (comma-separated non-negative integers)");
    ids.push_back(int32_t(v));
  }
  if (ids.empty()) throw Error("--tokens", "no token ids given");
  return ids;
}

void run_llama_logits(const LlamaLogitsArgs& args) {
  const std::vector<int32_t> ids = parse_tokens(args.tokens);
  const auto t0 = std::chrono::steady_clock::now();
  const model::WorldModel m =
      model::WorldModel::load_hf(args.hf, model::ModelOptions{args.device, args.dtype});
  const auto t1 = std::chrono::steady_clock::now();
  model::TokenSequence seq;
  seq.append(ids);
  const model::Matrix logits = m.forward_logits(seq);  // validates ids against the vocabulary
  const auto t2 = std::chrono::steady_clock::now();
  NpyArray a;
  a.descr = "<f4";
  a.shape = {size_t(logits.rows), size_t(logits.cols)};
  a.data.resize(logits.values.size() * sizeof(float));
  std::memcpy(a.data.data(), logits.values.data(), a.data.size());
  write_npy(args.out, a);
  std::printf("%s: %lld x %lld float32 logits (%s, %lld parameters; load %.2f s, forward %.2f s)\n",
              args.out.c_str(), static_cast<long long>(logits.rows),
              static_cast<long long>(logits.cols), m.config().name.c_str(),
              static_cast<long long>(m.parameter_count()),
              std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count());
}

}  // namespace

void add_llama_command(CLI::App& app) {
  CLI::App* llama = app.add_subcommand(
      "llama", "Run a Hugging Face LLaMA checkpoint (logits: check the forward pass)");
  llama->require_subcommand(1);
  auto args = std::make_shared<LlamaLogitsArgs>();
  CLI::App* cmd = llama->add_subcommand(
      "logits", "Write the plain causal LLaMA's (T, V) float32 logits of a token list as .npy");
  cmd->add_option("--hf", args->hf,
                  "Hugging Face model folder: config.json + model.safetensors or "
                  "model.safetensors.index.json")
      ->required();
  cmd->add_option("--tokens,-t", args->tokens, "Token ids, comma-separated, e.g. 1,5,9")
      ->required();
  cmd->add_option("--out,-o", args->out, "The .npy to write")->required();
  cmd->add_option("--device", args->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option(
         "--dtype", args->dtype,
         "Weights and matmuls: float32 or bfloat16 (RMSNorm, softmax, logits stay float32)")
      ->capture_default_str();
  cmd->callback([args] { run_llama_logits(*args); });
}

}  // namespace occ::app
