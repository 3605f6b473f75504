// Runs a baseline forecaster over every sample of a split and writes the forecast folder
// (analysis/forecast_io.h): one forecast.npz per sample, then forecast.json last, so a folder
// with a manifest is complete.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

#include "analysis/baselines.h"
#include "analysis/evaluate.h"
#include "scenes/scene.h"

namespace occ {

struct BaselineRunStats {
  size_t samples = 0;
  double seconds = 0;
};

BaselineRunStats run_baseline(const Dataset& dataset, std::string_view split,
                              const std::filesystem::path& out_dir, const BaselineOptions& options,
                              int history_frames = 5, int threads = 2,
                              const ProgressFn& progress = {});

}  // namespace occ
