// Whole-set evaluation: forecasts on disk (analysis/forecast_io.h) against a dataset's ground
// truth, and reconstructions (single frames) against their labels. Scenes are spread over worker
// threads, each with its own accumulators, merged at the end, so numbers do not depend on the
// thread count.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "analysis/planning_metrics.h"
#include "analysis/protocol.h"
#include "scenes/scene.h"

namespace occ {

// Called after each sample or frame: (done, total, label of the last one). May be called from
// worker threads, but never concurrently.
using ProgressFn = std::function<void(size_t done, size_t total, const std::string& label)>;

struct EvalOptions {
  MetricConvention convention = MetricConvention::OccWorld;
  std::string split = "val";
  int threads = 2;
  bool planning = true;  // skip to score occupancy only
  ProgressFn progress;
};

struct ForecastEvaluation {
  ForecastManifest manifest;
  std::string split;
  size_t samples = 0;
  OccupancyMetrics occupancy{6};
  PlanningMetrics planning{6};
  bool has_planning = false;              // false when skipped or no sample has a GT trajectory
  size_t samples_without_trajectory = 0;  // left out of the planning metrics
  double seconds = 0;                     // wall time
};

// Scores every sample of the split (analysis/protocol.h with the manifest's history and horizon)
// against its ground truth. A missing or damaged forecast throws occ::Error naming the file.
ForecastEvaluation evaluate_forecasts(const Dataset& dataset,
                                      const std::filesystem::path& forecast_dir,
                                      const EvalOptions& options);

struct ReconstructionEvaluation {
  size_t frames = 0;   // frames scored
  size_t missing = 0;  // frames of the split without a reconstruction
  OccupancyMetrics occupancy = OccupancyMetrics::reconstruction();
  double seconds = 0;
};

// <recon_dir>/<scene>/<token>/labels.npz (the layout of gts/, as `occ reconstruct` writes it; a
// recon_dir that holds gts/ is accepted too). Frames of the split without a file are counted as
// missing; none at all throws.
std::filesystem::path reconstruction_path(const std::filesystem::path& recon_dir,
                                          const std::string& scene, const std::string& token);
ReconstructionEvaluation evaluate_reconstruction(const Dataset& dataset,
                                                 const std::filesystem::path& recon_dir,
                                                 const EvalOptions& options);

}  // namespace occ
