#include "analysis/baseline_runner.h"

#include "analysis/forecast_runner.h"
#include "scenes/occ3d_io.h"

namespace occ {

BaselineRunStats run_baseline(const Dataset& dataset, std::string_view split,
                              const std::filesystem::path& out_dir, const BaselineOptions& options,
                              int history_frames, int threads, const ProgressFn& progress) {
  ForecastManifest m;
  m.method = options.method == BaselineMethod::Copy ? "copy" : "warp";
  m.horizon = options.horizon;
  m.history_frames = history_frames;
  m.notes = describe(options) + "; trajectory: constant-velocity ego planner";
  return run_forecaster(
      dataset, split, out_dir, m,
      [&](const SampleRef& s, int) {
        // Only the last observed frame is read: these baselines ignore older history.
        const OccupancyGrid last =
            read_labels_npz(frame_labels_path(dataset.root, *s.scene, s.current()));
        return baseline_forecast(*s.scene, s.frame, last, options);
      },
      threads, progress);
}

}  // namespace occ
