#include "studio/studio_data.h"

#include <algorithm>

#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "studio/scene_scores.h"
#include "views/frame_ref.h"

namespace occ::studio {

namespace fs = std::filesystem;

std::shared_ptr<StudioData> StudioData::open(const fs::path& data,
                                             const std::vector<fs::path>& forecasts) {
  std::shared_ptr<StudioData> d(new StudioData());
  d->source_ = data.string();
  std::error_code ec;
  fs::path labels = data;
  if (fs::is_directory(data, ec) && !fs::is_regular_file(data / kDatasetInfoFile, ec) &&
      fs::is_regular_file(data / "labels.npz", ec))
    labels = data / "labels.npz";
  if (fs::is_regular_file(labels, ec)) {
    // One frame someone sent: a scene of one frame, read now so a bad file fails at start.
    // Inside a dataset (ROOT/gts/SCENE/TOKEN/labels.npz) it keeps its frame record, so its ego
    // path is drawn, as occ render draws it for the same file (views/frame_ref.h).
    d->single_file_ = true;
    d->single_path_ = labels;
    views::LoadedFrame loaded = views::load_frame(views::parse_frame_ref(labels.string()));
    auto grid = std::make_shared<const OccupancyGrid>(std::move(loaded.grid));
    Scene scene;
    Frame frame;
    if (const Frame* record = loaded.frame()) {
      scene.name = loaded.scene()->name;
      frame = *record;
    } else {
      scene.name = labels.parent_path().filename().string();
      if (scene.name.empty()) scene.name = labels.filename().string();
      frame.token = labels.filename().string();
    }
    scene.frames.push_back(frame);
    d->dataset_.root = labels.parent_path().string();
    d->dataset_.scenes.push_back(std::move(scene));
    d->grids_.emplace_back(std::make_pair(0, 0), grid);
  } else if (fs::is_directory(data, ec)) {
    d->dataset_ = read_dataset(data);
    if (d->dataset_.scenes.empty()) throw Error(data.string(), "the dataset has no scenes");
  } else {
    throw Error(data.string(), "no such dataset folder or labels.npz");
  }
  d->scene_splits_.assign(d->dataset_.scenes.size(), "");
  for (const auto& [split, names] : d->dataset_.splits)
    for (const std::string& name : names)
      for (size_t s = 0; s < d->dataset_.scenes.size(); ++s)
        if (d->dataset_.scenes[s].name == name) d->scene_splits_[s] = split;

  for (const fs::path& dir : forecasts) {
    ForecastSource f;
    f.dir = dir;
    f.manifest = read_forecast_manifest(dir);
    f.label = !f.manifest.method.empty() ? f.manifest.method : dir.filename().string();
    d->forecasts_.push_back(std::move(f));
  }
  return d;
}

StudioData::~StudioData() = default;

SceneScores& StudioData::scores() {
  std::lock_guard<std::mutex> lock(wake_mutex_);
  if (!scores_)
    scores_ = std::make_unique<SceneScores>(*this, [this]() {
      std::function<void()> wake;
      {
        std::lock_guard<std::mutex> l(wake_mutex_);
        wake = wake_;
      }
      if (wake) wake();
    });
  return *scores_;
}

void StudioData::set_wake(std::function<void()> wake) {
  std::lock_guard<std::mutex> lock(wake_mutex_);
  wake_ = std::move(wake);
}

int StudioData::horizon() const {
  int h = 0;
  for (const ForecastSource& f : forecasts_) h = std::max(h, f.manifest.horizon);
  return h;
}

std::shared_ptr<const OccupancyGrid> StudioData::truth(int scene, int frame) {
  if (scene < 0 || scene >= int(dataset_.scenes.size()))
    throw Error(source_, "scene index " + std::to_string(scene) + " is out of range");
  const Scene& s = dataset_.scenes[size_t(scene)];
  if (frame < 0 || frame >= int(s.frames.size()))
    throw Error(source_, "scene '" + s.name + "' has no frame " + std::to_string(frame));
  const auto key = std::make_pair(scene, frame);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = grids_.begin(); it != grids_.end(); ++it)
      if (it->first == key) {
        grids_.splice(grids_.end(), grids_, it);
        return grids_.back().second;
      }
  }
  auto grid = std::make_shared<const OccupancyGrid>(
      read_labels_npz(frame_labels_path(dataset_.root, s, s.frames[size_t(frame)])));
  std::lock_guard<std::mutex> lock(mutex_);
  grids_.emplace_back(key, grid);
  // The single file's grid (first entry) is the only copy: never evict it.
  while (grids_.size() > kCachedGrids)
    grids_.erase(single_file_ ? std::next(grids_.begin()) : grids_.begin());
  return grid;
}

fs::path StudioData::truth_path(int scene, int frame) const {
  if (single_file_) return single_path_;
  const Scene& s = dataset_.scenes.at(size_t(scene));
  return frame_labels_path(dataset_.root, s, s.frames.at(size_t(frame)));
}

std::shared_ptr<const Forecast> StudioData::forecast_sample(int forecaster, int scene, int anchor) {
  if (forecaster < 0 || forecaster >= int(forecasts_.size()) || single_file_ || scene < 0 ||
      scene >= int(dataset_.scenes.size()) || anchor < 0 ||
      anchor >= int(dataset_.scenes[size_t(scene)].frames.size()))
    return nullptr;
  const auto key = std::make_tuple(forecaster, scene, anchor);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (missing_.count(key)) return nullptr;
    for (auto it = samples_.begin(); it != samples_.end(); ++it)
      if (it->first == key) {
        samples_.splice(samples_.end(), samples_, it);
        return samples_.back().second;
      }
  }
  const ForecastSource& f = forecasts_[size_t(forecaster)];
  const Scene& s = dataset_.scenes[size_t(scene)];
  const std::string& token = s.frames[size_t(anchor)].token;
  std::error_code ec;
  if (!fs::is_regular_file(forecast_sample_path(f.dir, s.name, token), ec)) {
    std::lock_guard<std::mutex> lock(mutex_);
    missing_[key] = true;
    return nullptr;
  }
  auto sample = std::make_shared<const Forecast>(
      read_forecast(f.dir, s.name, token, f.manifest.horizon, f.manifest.grid));
  std::lock_guard<std::mutex> lock(mutex_);
  samples_.emplace_back(key, sample);
  while (samples_.size() > kCachedForecasts) samples_.pop_front();
  return sample;
}

std::shared_ptr<const OccupancyGrid> StudioData::forecast(int forecaster, int scene, int frame,
                                                          int h) {
  if (forecaster < 0 || forecaster >= int(forecasts_.size()) || single_file_) return nullptr;
  if (h < 1 || h > forecasts_[size_t(forecaster)].manifest.horizon) return nullptr;
  const int anchor = frame - h;
  if (scene < 0 || scene >= int(dataset_.scenes.size()) || anchor < 0 ||
      frame >= int(dataset_.scenes[size_t(scene)].frames.size()))
    return nullptr;
  auto sample = forecast_sample(forecaster, scene, anchor);
  if (!sample) return nullptr;
  // Share the sample's storage: the step grid lives as long as the sample does.
  return std::shared_ptr<const OccupancyGrid>(sample, &sample->steps[size_t(h - 1)]);
}

}  // namespace occ::studio
