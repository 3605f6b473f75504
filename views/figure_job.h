// `occ figure` as a function: the paper figure of occupancy forecasting for one sample: rows
// (ground truth, each forecaster, the diff) by columns (future steps), one shared camera,
// per-panel captions (ego offset, mIoU), a class legend and a title, cropped to content, as
// PNG / PDF / SVG. The command fills a FigureJob from its options; the studio's figure export
// fills one from what it shows.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace occ::views {

struct FigureJob {
  std::string reference;     // DATASET:SCENE:FRAME (the last observed frame), or
  std::string data, sample;  // the older --data D --sample SCENE/FRAME
  std::vector<std::string> forecasts, labels, outputs;
  std::string steps = "1,2,3,4,5,6";
  std::string view = "overview";
  std::string backend = "embree";
  std::string gl = "auto";
  std::string quality = "high";
  std::string theme = "light";
  std::string diff = "first";
  std::string diff_mode = "all";
  std::string convention = "occworld";
  std::string palette = "occworld";
  std::string title;
  double dpi = 300;
  double width_in = 7.0;
  double font_size = 7;
  double aspect = 4.0 / 3.0;
  bool no_crop = false, no_trajectories = false;
  // Progress after each panel rendered (done, total over both passes); when empty and not
  // quiet, a progress line on stderr. quiet also drops the "wrote" and summary lines on stdout.
  std::function<void(size_t done, size_t total)> progress;
  bool quiet = false;
};

// Validates the job (occ::Error naming the option or file), renders every panel and writes each
// output.
void make_figure(const FigureJob& job);

// The job's `occ figure` options (everything after "figure"), progress and quiet left out.
std::vector<std::string> figure_arguments(const FigureJob& job);

}  // namespace occ::views
