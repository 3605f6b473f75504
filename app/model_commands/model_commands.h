// The model commands' plugin interface: `occ` lists train, tokenize and reconstruct in its help
// and hands their arguments to occ-model-commands.so (next to the executable, or at
// $OCC_MODEL_COMMANDS), which links libtorch. Loading libtorch runs ~0.8 s of static
// initialisers; keeping it in a plugin makes every other command start in milliseconds.
#pragma once

#include <CLI/CLI.hpp>

namespace occ::app {

// Bumped when the entry points' signatures change.
constexpr int kModelCommandsAbi = 1;

// Registers the model commands as pass-through subcommands of `app`; when one runs, its exit
// status lands in `status` (main returns it).
void add_model_commands(CLI::App& app, int& status);

}  // namespace occ::app
