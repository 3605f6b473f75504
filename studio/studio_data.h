// What the studio opened: a dataset (generated town or converted Occ3D) or a single labels.npz
// wrapped as a one-frame scene, plus any number of forecast folders. Grids are read on demand and
// kept in a small cache. Forecast panels walk like `occ video --walk rolling`: at scene frame n
// and horizon h (1..T) they show the forecast made at frame n - h, step h - 1, which is in frame
// n's ego frame like frame n's ground truth. Thread-safe.
#pragma once

#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "analysis/forecast_io.h"
#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ::studio {

class SceneScores;

struct ForecastSource {
  std::filesystem::path dir;
  ForecastManifest manifest;
  std::string label;  // the manifest's method, or the folder name
};

class StudioData {
 public:
  // `data`: a dataset root (with occ_infos.json), a labels.npz, or a folder holding one.
  // Throws occ::Error naming the path when it is none of these or a forecast folder is invalid.
  ~StudioData();
  static std::shared_ptr<StudioData> open(const std::filesystem::path& data,
                                          const std::vector<std::filesystem::path>& forecasts);

  const Dataset& dataset() const { return dataset_; }
  const std::string& source() const { return source_; }
  bool single_file() const { return single_file_; }
  const std::vector<ForecastSource>& forecasts() const { return forecasts_; }
  int horizon() const;  // the longest forecast horizon, 0 without forecasts
  // The split each scene belongs to ("" when none), in dataset order.
  const std::string& split_of(int scene) const { return scene_splits_[size_t(scene)]; }

  // Ground truth of scene `scene`, frame `frame`; throws occ::Error (out of range, unreadable).
  std::shared_ptr<const OccupancyGrid> truth(int scene, int frame);
  // The forecast grid shown at frame `frame` for horizon h, or nullptr when that forecaster
  // made no forecast at frame - h (or its horizon is shorter than h).
  std::shared_ptr<const OccupancyGrid> forecast(int forecaster, int scene, int frame, int h);
  // The whole forecast made at frame `anchor` (its last observed frame), or nullptr when that
  // forecaster made none there.
  std::shared_ptr<const Forecast> forecast_sample(int forecaster, int scene, int anchor);
  // The labels.npz of a frame (the single file's own path).
  std::filesystem::path truth_path(int scene, int frame) const;

  // Per-scene scores of the forecasts (studio/scene_scores.h), scored in the background.
  SceneScores& scores();
  // Called when more scores are ready (the studio wakes its render thread).
  void set_wake(std::function<void()> wake);

 private:
  StudioData() = default;

  std::string source_;
  bool single_file_ = false;
  std::filesystem::path single_path_;
  Dataset dataset_;
  std::vector<std::string> scene_splits_;
  std::vector<ForecastSource> forecasts_;

  std::mutex mutex_;
  // Least recently used first; small: a grid is 640 KB, a forecast sample six of them.
  static constexpr size_t kCachedGrids = 48, kCachedForecasts = 12;
  std::list<std::pair<std::pair<int, int>, std::shared_ptr<const OccupancyGrid>>> grids_;
  std::list<std::pair<std::tuple<int, int, int>, std::shared_ptr<const Forecast>>> samples_;
  std::map<std::tuple<int, int, int>, bool> missing_;  // forecast samples known absent

  std::mutex wake_mutex_;
  std::function<void()> wake_;
  std::unique_ptr<SceneScores> scores_;  // last: its thread stops before the rest goes
};

}  // namespace occ::studio
