// occ figure: the paper figure of occupancy forecasting for one sample: rows (ground truth, each
// forecaster, the diff) by columns (future steps), one shared camera, per-panel captions (ego
// offset, mIoU), a class legend and a title, cropped to content, as PNG / PDF / SVG. The options
// fill a views::FigureJob; views/figure_job.h makes the figure.
#include <memory>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "views/figure_job.h"

namespace occ::app {

// The command's options are the job's fields (views/figure_job.h does the work).
using FigureArgs = views::FigureJob;

void add_figure_command(CLI::App& app) {
  auto a = std::make_shared<FigureArgs>();
  CLI::App* cmd = app.add_subcommand(
      "figure",
      "The paper figure of a forecast: rows = ground truth, each forecaster, the diff; columns = future "
      "steps; one camera for all panels, cropped to content; per-panel captions (mIoU, ego offset), "
      "column times, class legend and title. PNG at --dpi, or vector PDF/SVG with embedded panels. "
      "See docs/RENDERING.md, \"Figures and meshes\".");
  cmd->add_option("sample", a->reference,
                  "the last observed frame: DATASET:SCENE:FRAME (FRAME an index or a token); see docs/RENDERING.md, "
                  "\"Frame references\"");
  cmd->add_option("--data", a->data, "dataset root (older spelling, with --sample)");
  cmd->add_option("--sample", a->sample, "SCENE/TOKEN or SCENE/INDEX with --data (older spelling of DATASET:SCENE:FRAME)");
  cmd->add_option("--forecast,-f", a->forecasts, "forecast folder (repeat for several forecasters)")->required();
  cmd->add_option("--label", a->labels, "row label per --forecast (default: the manifest's method)");
  cmd->add_option("-o,--output", a->outputs, "output file(s): .png, .pdf or .svg (repeat to write several)")
      ->required();
  cmd->add_option("--steps", a->steps, "future steps as columns, comma-separated (step s = s x 0.5 s)")
      ->capture_default_str();
  cmd->add_option("--view", a->view, "camera preset shared by all panels: overview, bev, chase, front, orbit")
      ->capture_default_str();
  cmd->add_option("--backend", a->backend, "embree (ray traced, best quality) or gl")->capture_default_str();
  cmd->add_option("--gl", a->gl, "GL context for --backend gl: auto (EGL if it initialises, else OSMesa), egl or osmesa")
      ->capture_default_str();
  cmd->add_option("--quality", a->quality, "high (2x2 supersampling; with embree also ambient occlusion) or draft (1 sample per pixel)")
      ->capture_default_str();
  cmd->add_option("--theme", a->theme, "light (white page) or dark")->capture_default_str();
  cmd->add_option("--diff", a->diff, "diff rows: first (first forecaster), all, none")->capture_default_str();
  cmd->add_option("--diff-mode", a->diff_mode, "all (correct voxels in class colours) or errors")
      ->capture_default_str();
  cmd->add_option("--metric", a->convention, "per-panel mIoU convention: occworld or occ3d")->capture_default_str();
  cmd->add_option("--palette", a->palette, "class colours: occworld or nuscenes")->capture_default_str();
  cmd->add_option("--title", a->title, "figure title (default: names the scene)");
  cmd->add_option("--dpi", a->dpi, "resolution of the PNG and of the panels embedded in PDF/SVG")
      ->capture_default_str()
      ->check(CLI::Range(30.0, 1200.0));
  cmd->add_option("--width", a->width_in, "page width in inches (7 = two-column text width)")
      ->capture_default_str()
      ->check(CLI::Range(2.0, 40.0));
  cmd->add_option("--font-size", a->font_size, "base font size in points")->capture_default_str()->check(CLI::Range(4.0, 24.0));
  cmd->add_option("--aspect", a->aspect, "width / height of the rendered view before cropping")->capture_default_str();
  cmd->add_flag("--no-crop", a->no_crop, "keep the whole rendered view instead of cropping to content");
  cmd->add_flag("--no-trajectories", a->no_trajectories, "don't draw ego paths");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress lines");
  cmd->callback([a] { views::make_figure(*a); });
}

}  // namespace occ::app
