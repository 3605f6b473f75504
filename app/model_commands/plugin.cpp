// The entry point of occ-model-commands.so: `occ` loads this plugin only to run a model command
// (train, tokenize, reconstruct), so libtorch's start-up cost stays out of every other command.
// argv is what the user typed, e.g. {"occ", "tokenize", "frame.npz", "-o", "t.npy"}.
#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/model_commands/model_commands.h"
#include "app/run_cli.h"

extern "C" int occ_model_commands_main(int argc, char** argv) {
  CLI::App app{"occ: OccLLaMA world model, offscreen occupancy renderer and analysis studio"};
  app.name("occ");
  app.require_subcommand(1);
  occ::app::add_train_command(app);
  occ::app::add_tokenize_command(app);
  occ::app::add_reconstruct_command(app);
  occ::app::add_model_forecast_command(app);
  occ::app::add_llama_command(app);
  occ::app::add_answer_commands(app);
  return occ::app::run_cli(app, argc, argv);
}

extern "C" int occ_model_commands_abi() { return occ::app::kModelCommandsAbi; }
