// Per-scene forecast scores for the dataset browser and the metrics panel's horizon curves: for
// each forecaster, every scene's OccupancyMetrics (the accumulator `occ eval` uses) over every
// anchor it made a forecast at, at every step of its horizon. Scored on a background thread the
// first time they are asked for; the UI shows what is done so far.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "analysis/occupancy_metrics.h"

namespace occ::studio {

class StudioData;

struct ScoreView {
  int done = 0, total = 0;  // scenes scored so far, scenes
  // Per scene at the asked step (nullopt: not scored yet, or no forecast in that scene).
  std::vector<std::optional<StepScores>> scenes;
  // The horizon curves, one value per step (NaN: nothing scored there): the asked scene's and
  // every scene scored so far, mIoU and IoU.
  std::vector<double> scene_curve, all_curve;          // mIoU
  std::vector<double> scene_iou_curve, all_iou_curve;  // IoU
};

class SceneScores {
 public:
  // `data` must outlive this object; `wake` is called after each scene is scored.
  SceneScores(StudioData& data, std::function<void()> wake);
  ~SceneScores();
  SceneScores(const SceneScores&) = delete;
  SceneScores& operator=(const SceneScores&) = delete;

  // What is known of forecaster `forecaster` under `convention`: starts scoring it when new.
  // `step` is 1-based (1 = 0.5 s ahead); `scene` picks scene_curve.
  ScoreView view(int forecaster, MetricConvention convention, int step, int scene);
  // Blocks until `forecaster` under `convention` is scored (tests).
  void wait(int forecaster, MetricConvention convention);
  // Counts the scenes scored so far (all tables): a changed value means new numbers to show.
  int generation() const { return generation_.load(); }

 private:
  using Key = std::pair<int, int>;  // forecaster, convention
  struct Table {
    std::vector<std::optional<OccupancyMetrics>> scenes;  // filled in order
    int done = 0;
  };
  void run();
  // Every anchor of one scene with a forecast, each step against the truth it predicts.
  std::optional<OccupancyMetrics> score_scene(int forecaster, MetricConvention convention,
                                              int scene);

  StudioData& data_;
  std::function<void()> wake_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<Key, Table> tables_;
  std::vector<Key> queue_;
  bool stopping_ = false;
  std::atomic<int> generation_{0};
  std::thread thread_;
};

}  // namespace occ::studio
