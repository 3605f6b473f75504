#include "analysis/evaluate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "analysis/parallel.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ForecastEvaluation evaluate_forecasts(const Dataset& dataset,
                                      const std::filesystem::path& forecast_dir,
                                      const EvalOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  ForecastEvaluation result;
  result.manifest = read_forecast_manifest(forecast_dir);
  result.split = options.split;
  const ForecastManifest& m = result.manifest;
  const ForecastProtocol protocol{m.history_frames, m.horizon};
  const std::vector<const Scene*> scenes = dataset.split(options.split);

  size_t total = 0;
  for (const Scene* s : scenes) total += scene_samples(*s, protocol).size();
  if (total == 0)
    throw Error(dataset.root, "split \"" + options.split + "\" has no scene long enough for " +
                                  std::to_string(m.history_frames) + " observed + " +
                                  std::to_string(m.horizon) + " future frames");

  const int workers = std::max(1, options.threads);
  std::vector<OccupancyMetrics> occ(size_t(workers),
                                    OccupancyMetrics(m.horizon, options.convention));
  std::vector<PlanningMetrics> plan(size_t(workers), PlanningMetrics(m.horizon));
  std::vector<size_t> no_trajectory(size_t(workers), 0);
  ProgressCounter progress(options.progress, total);
  const BevGrid bev_prototype;

  parallel_for(scenes.size(), workers, [&](size_t si, int w) {
    const Scene& scene = *scenes[si];
    const auto samples = scene_samples(scene, protocol);
    std::map<int, OccupancyGrid> gt_cache;  // frame index -> labels, each read once per scene
    auto gt = [&](int f) -> const OccupancyGrid& {
      auto it = gt_cache.find(f);
      if (it == gt_cache.end()) {
        const auto path = frame_labels_path(dataset.root, scene, scene.frames[size_t(f)]);
        it = gt_cache.emplace(f, read_labels_npz(path, m.grid)).first;
      }
      return it->second;
    };
    for (const SampleRef& s : samples) {
      const Forecast fc =
          read_forecast(forecast_dir, scene.name, s.current().token, m.horizon, m.grid);
      const std::string where =
          forecast_sample_path(forecast_dir, scene.name, s.current().token).string();
      for (int t = 0; t < m.horizon; ++t)
        occ[size_t(w)].add(t, fc.steps[size_t(t)], gt(s.frame + t + 1), where);
      // Datasets converted without VAD infos have no ego future: planning skips those samples.
      const bool has_gt_trajectory = s.current().ego_future.points.size() >= size_t(m.horizon);
      if (!has_gt_trajectory) no_trajectory[size_t(w)]++;
      if (options.planning && has_gt_trajectory)
        plan[size_t(w)].add(fc.ego_trajectory, s.current().ego_future,
                            future_obstacles(scene, s.frame, m.horizon, bev_prototype), where);
      // Frames no later sample of this scene needs are dropped to keep memory flat.
      gt_cache.erase(gt_cache.begin(), gt_cache.lower_bound(s.frame + 2));
      progress.tick(s.label());
    }
  });

  result.occupancy = OccupancyMetrics(m.horizon, options.convention);
  result.planning = PlanningMetrics(m.horizon);
  for (const auto& o : occ) result.occupancy.merge(o);
  for (const auto& p : plan) result.planning.merge(p);
  for (size_t n : no_trajectory) result.samples_without_trajectory += n;
  result.has_planning = options.planning && result.samples_without_trajectory < total;
  result.samples = total;
  result.seconds = seconds_since(t0);
  return result;
}

std::filesystem::path reconstruction_path(const std::filesystem::path& recon_dir,
                                          const std::string& scene, const std::string& token) {
  const std::filesystem::path direct = recon_dir / scene / token / "labels.npz";
  if (std::filesystem::exists(direct)) return direct;
  const std::filesystem::path nested = recon_dir / "gts" / scene / token / "labels.npz";
  if (std::filesystem::exists(nested)) return nested;
  return direct;
}

ReconstructionEvaluation evaluate_reconstruction(const Dataset& dataset,
                                                 const std::filesystem::path& recon_dir,
                                                 const EvalOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::filesystem::is_directory(recon_dir))
    throw Error(recon_dir.string(), "reconstruction folder does not exist");
  const std::vector<const Scene*> scenes = dataset.split(options.split);
  size_t total = 0;
  for (const Scene* s : scenes) total += s->frames.size();

  const int workers = std::max(1, options.threads);
  std::vector<OccupancyMetrics> occ(size_t(workers),
                                    OccupancyMetrics::reconstruction(options.convention));
  std::vector<size_t> scored(size_t(workers), 0), missing(size_t(workers), 0);
  ProgressCounter progress(options.progress, total);
  parallel_for(scenes.size(), workers, [&](size_t si, int w) {
    const Scene& scene = *scenes[si];
    for (const Frame& f : scene.frames) {
      const auto path = reconstruction_path(recon_dir, scene.name, f.token);
      if (!std::filesystem::exists(path)) {
        missing[size_t(w)]++;
      } else {
        const OccupancyGrid pred = read_labels_npz(path);
        const OccupancyGrid truth = read_labels_npz(frame_labels_path(dataset.root, scene, f));
        occ[size_t(w)].add(0, pred, truth, path.string());
        scored[size_t(w)]++;
      }
      progress.tick(scene.name + "/" + f.token);
    }
  });
  ReconstructionEvaluation r;
  r.occupancy = OccupancyMetrics::reconstruction(options.convention);
  for (int w = 0; w < workers; ++w) {
    r.occupancy.merge(occ[size_t(w)]);
    r.frames += scored[size_t(w)];
    r.missing += missing[size_t(w)];
  }
  if (r.frames == 0)
    throw Error(recon_dir.string(), "no reconstruction of any frame of split \"" + options.split +
                                        "\" (expected <scene>/<token>/labels.npz)");
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace occ
