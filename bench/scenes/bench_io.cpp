// Scenes IO speed: reading and writing Occ3D frames (labels.npz) and the dataset info JSON.
// Run: build-io/bin/bench_scenes_io (figures in docs/PERFORMANCE.md, "Scenes: IO").
#include <filesystem>
#include <fstream>
#include <string>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "scenes/atomic_file.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

const fs::path kSample = fs::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("occ-bench-io-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The whole frame: open the zip, inflate three members, parse headers, check labels and masks.
void BM_ReadLabelsNpz(benchmark::State& state) {
  for (auto _ : state) {
    OccupancyGrid g = read_labels_npz(kSample);
    benchmark::DoNotOptimize(g.semantics.data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * 3 * 640000);
}
BENCHMARK(BM_ReadLabelsNpz)->Unit(benchmark::kMillisecond);

void BM_WriteLabelsNpz(benchmark::State& state) {
  OccupancyGrid g = read_labels_npz(kSample);
  fs::path out = scratch_dir() / "labels.npz";
  for (auto _ : state) write_labels_npz(out, g);
  fs::remove_all(out.parent_path());
}
BENCHMARK(BM_WriteLabelsNpz)->Unit(benchmark::kMillisecond);

void BM_ParseNpyHeaderAndCopy(benchmark::State& state) {
  std::vector<uint8_t> bytes =
      serialize_npy(make_u8_array({200, 200, 16}, std::vector<uint8_t>(640000, 17)));
  for (auto _ : state) {
    NpyArray a = parse_npy(bytes.data(), bytes.size(), "bench");
    benchmark::DoNotOptimize(a.data.data());
  }
}
BENCHMARK(BM_ParseNpyHeaderAndCopy)->Unit(benchmark::kMicrosecond);

// A dataset of `scenes` x 40 frames with 30 agents each (nuScenes has 850 scenes).
Dataset synthetic_dataset(int scenes) {
  Dataset ds;
  for (int s = 0; s < scenes; ++s) {
    Scene scene;
    scene.name = "scene-" + std::to_string(s);
    for (int i = 0; i < 40; ++i) {
      Frame f;
      f.token = "t" + std::to_string(s) + "_" + std::to_string(i);
      f.timestamp = 0.5 * i;
      f.ego_to_global.translate(Eigen::Vector3d(0.37 * i, 1.3 * s, 0.0));
      f.ego_speed = 7.123;
      f.ego_future =
          Trajectory::from_offsets(std::vector<Eigen::Vector2d>(6, {3.21, 0.05}), CoordFrame::Ego);
      for (int k = 0; k < 30; ++k) {
        AgentBox a;
        a.track_id = k;
        a.center_ego = Eigen::Vector3d(k * 1.7 - 20, k * 0.9 - 10, 0.8);
        a.size = Eigen::Vector3d(4.5, 1.9, 1.6);
        a.yaw_ego = 0.01 * k;
        a.velocity_ego = Eigen::Vector2d(5.5, 0.1);
        a.future = Trajectory::from_offsets(std::vector<Eigen::Vector2d>(6, {2.75, 0.05}),
                                            CoordFrame::Ego);
        f.agents.push_back(a);
      }
      scene.frames.push_back(f);
    }
    ds.scenes.push_back(scene);
    ds.splits["train"].push_back(scene.name);
  }
  return ds;
}

void BM_WriteDatasetInfo(benchmark::State& state) {
  Dataset ds = synthetic_dataset(int(state.range(0)));
  fs::path root = scratch_dir();
  for (auto _ : state) write_dataset_info(ds, root);
  state.counters["MB"] = double(fs::file_size(root / kDatasetInfoFile)) / 1e6;
  fs::remove_all(root);
}
BENCHMARK(BM_WriteDatasetInfo)->Arg(85)->Unit(benchmark::kMillisecond)->Iterations(2);

// Reading includes the check that every frame exists on disk (empty placeholder files here).
void BM_ReadDataset(benchmark::State& state) {
  Dataset ds = synthetic_dataset(int(state.range(0)));
  fs::path root = scratch_dir();
  write_dataset_info(ds, root);
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) {
      fs::path p = frame_labels_path(root, s, f);
      fs::create_directories(p.parent_path());
      std::ofstream(p).put('\0');
    }
  for (auto _ : state) {
    Dataset back = read_dataset(root);
    benchmark::DoNotOptimize(back.scenes.data());
  }
  fs::remove_all(root);
}
BENCHMARK(BM_ReadDataset)->Arg(85)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
