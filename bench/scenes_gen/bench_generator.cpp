// World generator speed: the per-scene setup (roads, layout, traffic, map), each per-frame stage
// and the whole pipeline including labels.npz writing. Target: >= 20 frames/s overall on the
// project's 2-core machine (850 x 40 frames in < 30 min).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "scenes/gen/scene_builder.h"
#include "scenes/gen/sensors.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace {

occ::GeneratorOptions options(int frames) {
  occ::GeneratorOptions o;
  o.frames = frames;
  o.seed = 7;
  return o;
}

const occ::gen::SceneWorld& shared_world() {
  static const occ::gen::SceneWorld world = occ::gen::build_scene_world(options(40), 0);
  return world;
}

void BM_SceneSetup(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(occ::gen::build_scene_world(options(40), 0));
}
BENCHMARK(BM_SceneSetup)->Unit(benchmark::kMillisecond);

void BM_Voxelise(benchmark::State& state) {
  const auto& w = shared_world();
  int f = 0;
  for (auto _ : state) {
    auto g = occ::gen::voxelise_frame(w.map, w.statics.columns, occ::gen::agent_boxes(w, f),
                                      occ::gen::ego_pose(w, f));
    benchmark::DoNotOptimize(g.semantics.data());
    f = (f + 7) % 40;
  }
}
BENCHMARK(BM_Voxelise)->Unit(benchmark::kMillisecond);

// LiDAR labels: the per-scene accumulation of all sweeps (included in BM_SceneSetup) and the
// per-keyframe voxelisation of the hits.
void BM_AccumulateHits(benchmark::State& state) {
  const auto& w = shared_world();
  std::vector<occ::gen::EgoPose2> poses;
  for (int f = 0; f < 40; ++f) poses.push_back(occ::gen::ego_pose(w, f));
  uint64_t rays = 0;
  for (auto _ : state) {
    const auto hits = occ::gen::accumulate_hits(w.map, w.traffic, poses);
    rays = hits.rays;
    benchmark::DoNotOptimize(hits.statics.data());
  }
  state.counters["rays"] = double(rays);
  state.counters["static_points"] = double(w.hits.statics.size());
}
BENCHMARK(BM_AccumulateHits)->Unit(benchmark::kMillisecond);

void BM_VoxeliseHits(benchmark::State& state) {
  const auto& w = shared_world();
  int f = 0;
  for (auto _ : state) {
    auto g = occ::gen::voxelise_hits(w.hits, occ::gen::agent_boxes(w, f), occ::gen::ego_pose(w, f));
    benchmark::DoNotOptimize(g.semantics.data());
    f = (f + 7) % 40;
  }
}
BENCHMARK(BM_VoxeliseHits)->Unit(benchmark::kMillisecond);

void BM_LidarMask(benchmark::State& state) {
  const auto& w = shared_world();
  auto g = occ::gen::voxelise_frame(w.map, w.statics.columns, occ::gen::agent_boxes(w, 10),
                                    occ::gen::ego_pose(w, 10));
  for (auto _ : state) occ::gen::lidar_mask(g, g.mask_lidar);
}
BENCHMARK(BM_LidarMask)->Unit(benchmark::kMillisecond);

void BM_CameraMask(benchmark::State& state) {
  const auto& w = shared_world();
  auto g = occ::gen::voxelise_frame(w.map, w.statics.columns, occ::gen::agent_boxes(w, 10),
                                    occ::gen::ego_pose(w, 10));
  for (auto _ : state) occ::gen::camera_mask(g, g.mask_camera);
}
BENCHMARK(BM_CameraMask)->Unit(benchmark::kMillisecond);

void BM_WriteLabels(benchmark::State& state) {
  const auto& w = shared_world();
  const auto g = occ::gen::make_grid(w, options(40), 10);
  const auto path = std::filesystem::temp_directory_path() / "occ_bench_gen_labels.npz";
  for (auto _ : state) occ::write_labels_npz(path, g);
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteLabels)->Unit(benchmark::kMillisecond);

// Whole pipeline: 2 scenes x 40 frames on all cores, npz and info JSON written.
void BM_GenerateDataset(benchmark::State& state) {
  const auto out = std::filesystem::temp_directory_path() / "occ_bench_gen_dataset";
  occ::GeneratorOptions o = options(40);
  o.scenes = 2;
  for (auto _ : state) occ::generate_dataset(o, out);
  state.counters["frames_per_s"] = benchmark::Counter(
      double(o.scenes * o.frames) * double(state.iterations()), benchmark::Counter::kIsRate);
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_GenerateDataset)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
