// generate_dataset: scenes (or, for fewer scenes than threads, the frames of a scene) are
// spread over worker threads. Every frame is a pure function of (seed, scene, frame), so the
// bytes written never depend on the schedule.
#include "scenes/generator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "scenes/error.h"
#include "scenes/gen/scene_builder.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {

// Runs fn(i) for i in [0, count) on `threads` threads; rethrows the first exception.
template <typename Fn>
void parallel_for(int count, int threads, Fn&& fn) {
  threads = std::max(1, std::min(threads, count));
  if (threads == 1) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (;;) {
        const int i = next.fetch_add(1);
        if (i >= count) return;
        try {
          fn(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
          next.store(count);
        }
      }
    });
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

// Every k-th scene goes to "val", spread evenly over the set.
std::map<std::string, std::vector<std::string>> make_splits(const std::vector<Scene>& scenes,
                                                            double ratio) {
  std::map<std::string, std::vector<std::string>> splits;
  splits["train"];
  splits["val"];
  const int n = int(scenes.size());
  const int n_val = std::clamp(int(std::lround(n * ratio)), ratio > 0 && n > 1 ? 1 : 0, n);
  std::vector<bool> is_val(size_t(n), false);
  for (int k = 0; k < n_val; ++k) is_val[size_t((2 * k + 1) * n / (2 * n_val))] = true;
  for (int i = 0; i < n; ++i)
    splits[is_val[size_t(i)] ? "val" : "train"].push_back(scenes[size_t(i)].name);
  return splits;
}

}  // namespace

void GeneratorOptions::validate() const {
  const std::string where = "generator options";
  if (scenes < 1) throw Error(where, "--scenes must be at least 1, got " + std::to_string(scenes));
  if (frames < 1 || frames > 2000)
    throw Error(where, "--frames must be in 1..2000, got " + std::to_string(frames));
  if (!(val_ratio >= 0 && val_ratio <= 1)) throw Error(where, "--val-ratio must be in [0, 1]");
  if (threads < 0) throw Error(where, "--threads must be >= 0");
  if (lidar_beams < 1 || lidar_beams > 256) throw Error(where, "--lidar-beams must be in 1..256");
  if (sweep_interleave < 1 || sweep_interleave > 64)
    throw Error(where, "--sweep-interleave must be in 1..64");
  if (!(camera_step_deg >= 0.05 && camera_step_deg <= 5))
    throw Error(where, "--camera-step must be in [0.05, 5] degrees");
  for (double d : {vehicle_density, pedestrian_density, parked_density})
    if (!(d >= 0 && d <= 10)) throw Error(where, "densities must be in [0, 10]");
  if (scene_prefix.empty() || scene_prefix.find_first_of("/\\") != std::string::npos)
    throw Error(where, "--scene-prefix must be a non-empty name without slashes");
}

GeneratedScene generate_scene(const GeneratorOptions& options, int scene_index) {
  options.validate();
  const gen::SceneWorld world = gen::build_scene_world(options, scene_index);
  GeneratedScene out;
  out.scene.name = gen::scene_name(options, scene_index);
  out.grids.resize(size_t(options.frames));
  out.scene.frames.resize(size_t(options.frames));
  parallel_for(options.frames, resolve_threads(options.threads), [&](int f) {
    out.scene.frames[size_t(f)] = gen::make_frame(world, options, scene_index, f);
    out.grids[size_t(f)] = gen::make_grid(world, options, f);
  });
  return out;
}

Dataset generate_dataset(const GeneratorOptions& options, const std::filesystem::path& out,
                         const ProgressFn& progress) {
  options.validate();
  Dataset ds;
  ds.root = out.string();
  ds.scenes.resize(size_t(options.scenes));
  const int threads = resolve_threads(options.threads);

  std::mutex progress_mutex;
  GeneratorProgress state;
  state.frames_total = options.scenes * options.frames;
  state.scenes_total = options.scenes;
  auto frame_done = [&](bool scene_finished) {
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++state.frames_done;
    if (scene_finished) ++state.scenes_done;
    if (progress) progress(state);
  };

  auto write_frame = [&](const gen::SceneWorld& world, int s, int f) {
    Scene& scene = ds.scenes[size_t(s)];
    scene.frames[size_t(f)] = gen::make_frame(world, options, s, f);
    const OccupancyGrid grid = gen::make_grid(world, options, f);
    write_labels_npz(frame_labels_path(out, scene, scene.frames[size_t(f)]), grid);
  };

  if (options.scenes >= threads) {
    // Whole scenes per thread: no serial part at all.
    parallel_for(options.scenes, threads, [&](int s) {
      const gen::SceneWorld world = gen::build_scene_world(options, s);
      ds.scenes[size_t(s)].name = gen::scene_name(options, s);
      ds.scenes[size_t(s)].frames.resize(size_t(options.frames));
      for (int f = 0; f < options.frames; ++f) {
        write_frame(world, s, f);
        frame_done(f + 1 == options.frames);
      }
    });
  } else {
    for (int s = 0; s < options.scenes; ++s) {
      const gen::SceneWorld world = gen::build_scene_world(options, s);
      ds.scenes[size_t(s)].name = gen::scene_name(options, s);
      ds.scenes[size_t(s)].frames.resize(size_t(options.frames));
      std::atomic<int> left{options.frames};
      parallel_for(options.frames, threads, [&](int f) {
        write_frame(world, s, f);
        frame_done(left.fetch_sub(1) == 1);
      });
    }
  }
  ds.splits = make_splits(ds.scenes, options.val_ratio);
  write_dataset_info(ds, out);
  return ds;
}

}  // namespace occ
