// occ: the OccLLaMA studio's command line. Data flows scenes -> model/forecast -> analysis ->
// render/exports; each subcommand is one step of that flow (see `occ --help`).
#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/model_commands/model_commands.h"
#include "app/run_cli.h"

int main(int argc, char** argv) {
  CLI::App app{"occ: OccLLaMA world model, offscreen occupancy renderer and analysis studio"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "occ 0.1.0");

  // Data: generate and inspect datasets.
  occ::app::add_generate_command(app);
  occ::app::add_info_command(app);

  // Model: the scene tokenizer (train, tokenize, reconstruct), from a plugin that links libtorch.
  int model_command_status = 0;
  occ::app::add_model_commands(app, model_command_status);

  // Language and actions: the action vocabulary, questions, captions.
  occ::app::add_actions_command(app);
  occ::app::add_qa_generate_command(app);
  occ::app::add_caption_command(app);

  // Forecasts and their evaluation.
  occ::app::add_forecast_command(app);
  occ::app::add_eval_command(app);

  // Rendering: frames, forecasts and diffs to images.
  occ::app::add_render_command(app);

  // Videos: scenes, forecasts and diffs over time.
  occ::app::add_video_command(app);

  // Exports: meshes, figures and plots.
  occ::app::add_export_mesh_command(app);
  occ::app::add_figure_command(app);
  occ::app::add_plot_command(app);

  // The interactive studio in a browser.
  occ::app::add_studio_command(app);

  const int status = occ::app::run_cli(app, argc, argv);
  return status != 0 ? status : model_command_status;
}
