// The model commands' plugin interface: `occ` lists train, tokenize and reconstruct in its help
// and hands their arguments to occ-model-commands.so (next to the executable, or at
// $OCC_MODEL_COMMANDS), which links libtorch. Loading libtorch runs ~0.8 s of static
// initialisers; keeping it in a plugin makes every other command start in milliseconds.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace occ::app {

// Bumped when the entry points' signatures change.
constexpr int kModelCommandsAbi = 1;

// Registers the model commands as pass-through subcommands of `app`; when one runs, its exit
// status lands in `status` (main returns it).
void add_model_commands(CLI::App& app, int& status);

// Runs the plugin's main on `args` ({"occ", command, options...}) and returns its exit status;
// e.g. `occ forecast` hands its model methods (token-shift, occllama) over this way. Throws
// occ::Error naming the plugin when it cannot be loaded.
int run_model_command(std::vector<std::string> args);

}  // namespace occ::app
