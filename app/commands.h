// Each `occ` subcommand lives in its own cmd_<name>.cpp and adds itself to the CLI here.
// A command's callback throws occ::Error on bad input; main() prints it and exits non-zero.
#pragma once

#include <CLI/CLI.hpp>

namespace occ::app {

void add_generate_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_forecast_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_export_mesh_command(CLI::App& app);
void add_figure_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_video_command(CLI::App& app);
void add_studio_command(CLI::App& app);  // app/cmd_studio.cpp
// Language and actions (language/): actions fit, qa-generate, caption, train text-tokenizer.
void add_actions_command(CLI::App& app);
void add_qa_generate_command(CLI::App& app);
void add_caption_command(CLI::App& app);
// The model commands, built into the occ-model-commands plugin (app/model_commands/).
void add_train_command(CLI::App& app);
void add_train_thresholds_command(CLI::App& train);  // occ train thresholds, a subcommand of `train`
void add_tokenize_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_model_forecast_command(CLI::App& app);  // occ forecast's model methods
void add_llama_command(CLI::App& app);  // occ llama logits
void add_train_world_model_command(CLI::App& train);  // occ train world-model
void add_answer_commands(CLI::App& app);              // occ answer, occ ask

}  // namespace occ::app
