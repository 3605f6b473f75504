// Runs a forecaster over every sample of a split and writes the forecast folder
// (analysis/forecast_io.h): one forecast.npz per sample, then forecast.json last, so a folder
// with a manifest is complete. The baselines (analysis/baseline_runner.h) and the model's
// forecasters (token shift, the world model) all write through this one loop.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string_view>

#include "analysis/evaluate.h"
#include "analysis/forecast_io.h"
#include "analysis/protocol.h"
#include "scenes/scene.h"

namespace occ {

struct ForecastRunStats {
  size_t samples = 0;
  double seconds = 0;
};

// The forecast of one sample; `worker` in [0, threads) tells apart concurrent callers.
using SampleForecaster = std::function<Forecast(const SampleRef& sample, int worker)>;

// Forecasts every sample of `split` under manifest.history_frames / manifest.horizon, scenes
// spread over `threads` workers, and writes `manifest` (its dataset, split and grid filled in)
// last. Throws occ::Error naming the dataset when the split has no sample.
ForecastRunStats run_forecaster(const Dataset& dataset, std::string_view split,
                                const std::filesystem::path& out_dir, ForecastManifest manifest,
                                const SampleForecaster& forecast, int threads = 2,
                                const ProgressFn& progress = {});

}  // namespace occ
