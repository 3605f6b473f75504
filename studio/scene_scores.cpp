#include "studio/scene_scores.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/forecast_io.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "studio/studio_data.h"

namespace occ::studio {

SceneScores::SceneScores(StudioData& data, std::function<void()> wake)
    : data_(data), wake_(std::move(wake)) {
  thread_ = std::thread([this]() { run(); });
}

SceneScores::~SceneScores() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

std::optional<OccupancyMetrics> SceneScores::score_scene(int forecaster, MetricConvention conv,
                                                         int scene_index) {
  const ForecastSource& f = data_.forecasts()[size_t(forecaster)];
  const Scene& scene = data_.dataset().scenes[size_t(scene_index)];
  const int n = int(scene.frames.size()), horizon = f.manifest.horizon;
  std::optional<OccupancyMetrics> metrics;
  std::map<int, OccupancyGrid> truth;  // read once per scene, not through the UI's cache
  for (int anchor = 0; anchor + 1 < n; ++anchor) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return metrics;
    }
    const std::string& token = scene.frames[size_t(anchor)].token;
    const auto path = forecast_sample_path(f.dir, scene.name, token);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) continue;
    const Forecast fc = read_forecast(f.dir, scene.name, token, horizon, f.manifest.grid);
    if (!metrics) metrics.emplace(horizon, conv);
    for (int s = 1; s <= horizon && anchor + s < n; ++s) {
      auto it = truth.find(anchor + s);
      if (it == truth.end())
        it = truth
                 .emplace(anchor + s,
                          read_labels_npz(frame_labels_path(data_.dataset().root, scene,
                                                            scene.frames[size_t(anchor + s)])))
                 .first;
      metrics->add(s - 1, fc.steps[size_t(s - 1)], it->second, path.string());
    }
    for (auto t = truth.begin(); t != truth.end() && t->first <= anchor + 1;) t = truth.erase(t);
  }
  return metrics;
}

void SceneScores::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this]() { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    const Key key = queue_.front();
    const int scenes = int(data_.dataset().scenes.size());
    for (int s = tables_[key].done; s < scenes; ++s) {
      lock.unlock();
      std::optional<OccupancyMetrics> m;
      try {
        m = score_scene(key.first, MetricConvention(key.second), s);
      } catch (const Error& e) {
        // A damaged sample or a truth without the camera mask Occ3D needs: no score.
        std::fprintf(stderr, "studio: scores: %s\n", e.what());
      }
      lock.lock();
      if (stopping_) return;
      Table& t = tables_[key];
      t.scenes.push_back(std::move(m));
      t.done = s + 1;
      ++generation_;
      lock.unlock();
      wake_();
      cv_.notify_all();
      lock.lock();
    }
    queue_.erase(queue_.begin());
    cv_.notify_all();
  }
}

ScoreView SceneScores::view(int forecaster, MetricConvention conv, int step, int scene) {
  ScoreView v;
  v.total = int(data_.dataset().scenes.size());
  v.scenes.assign(size_t(v.total), std::nullopt);
  if (forecaster < 0 || forecaster >= int(data_.forecasts().size()) || data_.single_file())
    return v;
  const int horizon = data_.forecasts()[size_t(forecaster)].manifest.horizon;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto* c : {&v.scene_curve, &v.all_curve, &v.scene_iou_curve, &v.all_iou_curve})
    c->assign(size_t(horizon), nan);
  const Key key{forecaster, int(conv)};
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tables_.find(key);
  if (it == tables_.end()) {
    tables_[key];
    queue_.push_back(key);
    cv_.notify_all();
    return v;
  }
  const Table& t = it->second;
  v.done = t.done;
  std::optional<OccupancyMetrics> all;
  for (size_t s = 0; s < t.scenes.size(); ++s) {
    if (!t.scenes[s]) continue;
    const OccupancyMetrics& m = *t.scenes[s];
    if (step >= 1 && step <= m.steps() && m.frames(step - 1) > 0) v.scenes[s] = m.scores(step - 1);
    if (int(s) == scene)
      for (int k = 0; k < m.steps(); ++k)
        if (m.frames(k) > 0) {
          const StepScores sc = m.scores(k);
          v.scene_curve[size_t(k)] = sc.miou;
          v.scene_iou_curve[size_t(k)] = sc.iou;
        }
    if (!all) all.emplace(m.steps(), conv);
    all->merge(m);
  }
  if (all)
    for (int k = 0; k < all->steps(); ++k)
      if (all->frames(k) > 0) {
        const StepScores sc = all->scores(k);
        v.all_curve[size_t(k)] = sc.miou;
        v.all_iou_curve[size_t(k)] = sc.iou;
      }
  return v;
}

void SceneScores::wait(int forecaster, MetricConvention conv) {
  view(forecaster, conv, 1, 0);
  const Key key{forecaster, int(conv)};
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock,
           [&]() { return stopping_ || tables_[key].done >= int(data_.dataset().scenes.size()); });
}

}  // namespace occ::studio
