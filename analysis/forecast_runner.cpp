#include "analysis/forecast_runner.h"

#include <chrono>

#include "analysis/parallel.h"
#include "scenes/error.h"

namespace occ {

ForecastRunStats run_forecaster(const Dataset& dataset, std::string_view split,
                                const std::filesystem::path& out_dir, ForecastManifest manifest,
                                const SampleForecaster& forecast, int threads,
                                const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const ForecastProtocol protocol{manifest.history_frames, manifest.horizon};
  const std::vector<const Scene*> scenes = dataset.split(split);
  size_t total = 0;
  for (const Scene* s : scenes) total += scene_samples(*s, protocol).size();
  if (total == 0)
    throw Error(dataset.root, "split \"" + std::string(split) + "\" has no scene long enough for " +
                                  std::to_string(manifest.history_frames) + " observed + " +
                                  std::to_string(manifest.horizon) + " future frames");
  ProgressCounter counter(progress, total);
  parallel_for(scenes.size(), threads, [&](size_t si, int worker) {
    for (const SampleRef& s : scene_samples(*scenes[si], protocol)) {
      write_forecast(out_dir, forecast(s, worker));
      counter.tick(s.label());
    }
  });
  manifest.dataset = dataset.root;
  manifest.split = std::string(split);
  write_forecast_manifest(out_dir, manifest);
  ForecastRunStats st;
  st.samples = total;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace occ
