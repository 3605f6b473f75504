#include "analysis/baseline_runner.h"

#include <chrono>

#include "analysis/parallel.h"
#include "analysis/protocol.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {

BaselineRunStats run_baseline(const Dataset& dataset, std::string_view split,
                              const std::filesystem::path& out_dir, const BaselineOptions& options,
                              int history_frames, int threads, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const ForecastProtocol protocol{history_frames, options.horizon};
  const std::vector<const Scene*> scenes = dataset.split(split);
  size_t total = 0;
  for (const Scene* s : scenes) total += scene_samples(*s, protocol).size();
  if (total == 0)
    throw Error(dataset.root, "split \"" + std::string(split) + "\" has no scene long enough for " +
                                  std::to_string(history_frames) + " observed + " +
                                  std::to_string(options.horizon) + " future frames");
  ProgressCounter counter(progress, total);
  parallel_for(scenes.size(), threads, [&](size_t si, int) {
    const Scene& scene = *scenes[si];
    for (const SampleRef& s : scene_samples(scene, protocol)) {
      // Only the last observed frame is read: these baselines ignore older history.
      const OccupancyGrid last =
          read_labels_npz(frame_labels_path(dataset.root, scene, s.current()));
      write_forecast(out_dir, baseline_forecast(scene, s.frame, last, options));
      counter.tick(s.label());
    }
  });
  ForecastManifest m;
  m.method = options.method == BaselineMethod::Copy ? "copy" : "warp";
  m.horizon = options.horizon;
  m.history_frames = history_frames;
  m.dataset = dataset.root;
  m.split = std::string(split);
  m.notes = describe(options) + "; trajectory: constant-velocity ego planner";
  write_forecast_manifest(out_dir, m);
  BaselineRunStats st;
  st.samples = total;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace occ
