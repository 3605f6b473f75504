// `occ train|tokenize|reconstruct`: hands the arguments to the model-commands plugin.
#include <dlfcn.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "app/model_commands/model_commands.h"
#ifdef OCC_WITH_THREAD_ENVIRONMENT
#include "model/thread_environment.h"
#endif
#include "scenes/error.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

fs::path plugin_path() {
  if (const char* p = std::getenv("OCC_MODEL_COMMANDS"); p && *p) return p;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return (ec ? fs::path(".") : exe.parent_path()) / "occ-model-commands.so";
}

}  // namespace

int run_model_command(std::vector<std::string> args) {
#ifdef OCC_WITH_THREAD_ENVIRONMENT
  model::ensure_thread_environment();  // may re-execute occ once, before libtorch is loaded
#endif
  const fs::path path = plugin_path();
  // Loaded once per process and never closed: libtorch does not support being unloaded.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle)
    throw Error(
        path.string(),
        std::string("cannot load the model commands (build the occ_model_commands target, or "
                    "set OCC_MODEL_COMMANDS): ") +
            dlerror());
  using AbiFn = int (*)();
  using MainFn = int (*)(int, char**);
  auto abi = reinterpret_cast<AbiFn>(dlsym(handle, "occ_model_commands_abi"));
  auto main_fn = reinterpret_cast<MainFn>(dlsym(handle, "occ_model_commands_main"));
  if (!abi || !main_fn)
    throw Error(path.string(), "is not an occ model-commands plugin (entry points missing)");
  if (abi() != kModelCommandsAbi)
    throw Error(path.string(), "was built for interface " + std::to_string(abi()) +
                                   ", this occ needs " + std::to_string(kModelCommandsAbi) +
                                   " (rebuild both)");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return main_fn(int(args.size()), argv.data());
}

namespace {

// Replaces this process with occ-text-tokenizer (next to the executable); returns only by
// throwing when that cannot be started.
void run_text_tokenizer(std::vector<std::string> args) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path program = (ec ? fs::path(".") : exe.parent_path()) / "occ-text-tokenizer";
  std::vector<std::string> all{"occ train text-tokenizer"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  execv(program.c_str(), argv.data());
  throw Error(program.string(), "cannot run the text tokenizer trainer (build the occ target)");
}

}  // namespace

void add_model_commands(CLI::App& app, int& status) {
  struct Entry {
    const char* name;
    const char* description;
  };
  // The descriptions match the plugin's own subcommands (`occ <name> --help` shows the options).
  static const Entry entries[] = {
      {"train",
       "Train a model stage (tokenizer; thresholds: tune its decision rule; world-model: stages 2 "
       "and 3; text-tokenizer: SentencePiece on captions and questions, no libtorch needed)"},
      {"tokenize",
       "Encode occupancy into scene tokens: FRAME (labels.npz) -> .npy, or DATASET -> token cache "
       "folder"},
      {"answer", "Answer a question file with the world model -> answers.json (for occ eval --qa)"},
      {"ask", "Ask the world model one question about one frame (DATASET:SCENE:FRAME)"},
      {"reconstruct",
       "Encode and decode occupancy through the tokenizer (or decode a token .npy) into "
       "labels.npz"},
      {"llama", "Run a Hugging Face LLaMA checkpoint (logits: check the forward pass)"},
  };
  for (const Entry& e : entries) {
    CLI::App* cmd = app.add_subcommand(e.name, e.description);
    cmd->set_help_flag();  // --help passes through: the plugin knows the options
    cmd->prefix_command();
    const std::string name = e.name;
    cmd->callback([cmd, name, &status] {
      const std::vector<std::string> rest = cmd->remaining();
      // The text tokenizer needs no torch, and SentencePiece's protobuf-lite must not meet
      // libtorch's protobuf in one process: it is a program of its own, run in place of occ.
      if (name == "train" && !rest.empty() && rest[0] == "text-tokenizer") {
        run_text_tokenizer({rest.begin() + 1, rest.end()});
        return;
      }
      std::vector<std::string> args{"occ", name};
      for (const std::string& a : rest) args.push_back(a);
      status = run_model_command(std::move(args));
    });
  }
}

}  // namespace occ::app
