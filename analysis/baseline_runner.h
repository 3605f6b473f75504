// Runs a baseline forecaster over every sample of a split and writes the forecast folder
// through analysis/forecast_runner.h.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

#include "analysis/baselines.h"
#include "analysis/evaluate.h"
#include "analysis/forecast_runner.h"
#include "scenes/scene.h"

namespace occ {

using BaselineRunStats = ForecastRunStats;

BaselineRunStats run_baseline(const Dataset& dataset, std::string_view split,
                              const std::filesystem::path& out_dir, const BaselineOptions& options,
                              int history_frames = 5, int threads = 2,
                              const ProgressFn& progress = {});

}  // namespace occ
