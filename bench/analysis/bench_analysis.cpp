// Analysis benchmarks: the counting kernel, forecast reads, obstacle rasterising and a whole
// evaluation on synthetic grids, scaled to a nuScenes-sized validation split in
// docs/PERFORMANCE.md.
#include <filesystem>
#include <random>

#include <time.h>

#include <benchmark/benchmark.h>

#include "analysis/baseline_runner.h"
#include "analysis/evaluate.h"
#include "analysis/forecast_io.h"
#include "analysis/occupancy_metrics.h"
#include "analysis/planning_metrics.h"
#include "scenes/occ3d_io.h"
#include "synthetic_world.h"

namespace occ {
namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// A grid that looks like driving data: ground layer, sparse objects, ~94 % free.
std::vector<uint8_t> realistic_labels(uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> v(GridSpec().count(), kFree);
  std::uniform_int_distribution<int> cls(0, 16), coin(0, 99);
  for (size_t i = 0; i < v.size(); ++i) {
    const size_t k = i % 16;
    if (k <= 2 && coin(rng) < 70)
      v[i] = uint8_t(11 + coin(rng) % 4);
    else if (coin(rng) < 3)
      v[i] = uint8_t(cls(rng));
  }
  return v;
}

void BM_ConfusionAdd(benchmark::State& state) {
  const auto gt = realistic_labels(1), pred = realistic_labels(2);
  std::vector<uint8_t> mask(gt.size(), 1);
  for (size_t i = 0; i < mask.size(); i += 3) mask[i] = 0;
  const bool masked = state.range(0) != 0;
  for (auto _ : state) {
    ConfusionMatrix m;
    m.add(gt.data(), pred.data(), masked ? mask.data() : nullptr, gt.size());
    benchmark::DoNotOptimize(m.counts.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(gt.size()));
}
BENCHMARK(BM_ConfusionAdd)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

struct Fixture {
  testing::TempDir dir;
  Dataset dataset;
  std::filesystem::path forecast;
  Fixture() {
    testing::SyntheticWorldOptions o;
    o.frames = 20;
    dataset = testing::write_synthetic_dataset(dir.path() / "data", 2, o);
    forecast = dir.path() / "copy";
    run_baseline(dataset, "val", forecast, BaselineOptions{});
  }
};
Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_ReadForecast(benchmark::State& state) {
  Fixture& f = fixture();
  const Scene& s = f.dataset.scenes[0];
  for (auto _ : state)
    benchmark::DoNotOptimize(read_forecast(f.forecast, s.name, s.frames[6].token));
}
BENCHMARK(BM_ReadForecast)->Unit(benchmark::kMillisecond);

void BM_ReadLabels(benchmark::State& state) {
  Fixture& f = fixture();
  const Scene& s = f.dataset.scenes[0];
  const auto path = frame_labels_path(f.dataset.root, s, s.frames[6]);
  for (auto _ : state) benchmark::DoNotOptimize(read_labels_npz(path));
}
BENCHMARK(BM_ReadLabels)->Unit(benchmark::kMillisecond);

void BM_FutureObstacles(benchmark::State& state) {
  Fixture& f = fixture();
  const BevGrid proto;
  for (auto _ : state) benchmark::DoNotOptimize(future_obstacles(f.dataset.scenes[0], 5, 6, proto));
}
BENCHMARK(BM_FutureObstacles)->Unit(benchmark::kMicrosecond);

// Whole evaluation (IO included) of 2 scenes x 10 samples; per-sample time = time / 20.
void BM_EvaluateSplit(benchmark::State& state) {
  Fixture& f = fixture();
  EvalOptions o;
  o.threads = int(state.range(0));
  o.convention = MetricConvention::Occ3D;
  size_t samples = 0;
  for (auto _ : state) samples = evaluate_forecasts(f.dataset, f.forecast, o).samples;
  state.counters["samples"] = double(samples);
  state.counters["s_per_sample"] =
      benchmark::Counter(double(samples) * double(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EvaluateSplit)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A nuScenes-sized validation split: 150 scenes x 40 frames (4500 samples with 5 observed and 6
// future frames). To keep the setup cheap, scene 0 is written for real and the other 149 scenes'
// files are symbolic links to it (warm page cache, as on a second run); every sample is still
// read, inflated, checked and counted.
struct NuScenesSized {
  testing::TempDir dir;
  Dataset dataset;
  std::filesystem::path forecast;
  NuScenesSized() {
    namespace fs = std::filesystem;
    testing::SyntheticWorldOptions o;
    o.frames = 40;
    const fs::path root = dir.path() / "data";
    Dataset base = testing::write_synthetic_dataset(root, 1, o);
    forecast = dir.path() / "copy";
    run_baseline(base, "val", forecast, BaselineOptions{});
    const Scene& s0 = base.scenes[0];
    Dataset d;
    d.root = root.string();
    d.scenes.push_back(s0);
    d.splits["val"].push_back(s0.name);
    for (int i = 1; i < 150; ++i) {
      Scene s = testing::synthetic_scene("scene-" + std::to_string(2000 + i), o);
      for (size_t f = 0; f < s.frames.size(); ++f) {
        const fs::path link = frame_labels_path(root, s, s.frames[f]);
        fs::create_directories(link.parent_path());
        fs::create_symlink(frame_labels_path(root, s0, s0.frames[f]), link);
        const fs::path fsrc = forecast_sample_path(forecast, s0.name, s0.frames[f].token);
        if (!fs::exists(fsrc)) continue;
        const fs::path flink = forecast_sample_path(forecast, s.name, s.frames[f].token);
        fs::create_directories(flink.parent_path());
        fs::create_symlink(fsrc, flink);
      }
      d.splits["val"].push_back(s.name);
      d.scenes.push_back(std::move(s));
    }
    write_dataset_info(d, root);
    dataset = read_dataset(root);
  }
};

void BM_EvaluateNuScenesSizedVal(benchmark::State& state) {
  static NuScenesSized fx;
  EvalOptions o;
  o.threads = int(state.range(0));
  o.convention = MetricConvention::Occ3D;
  size_t samples = 0;
  // Process CPU time (all threads): on a shared, loaded machine wall time / 2 cores understates
  // what an idle 2-core machine does; cpu_s / 2 is that figure.
  const double cpu0 = process_cpu_seconds();
  for (auto _ : state) samples = evaluate_forecasts(fx.dataset, fx.forecast, o).samples;
  state.counters["samples"] = double(samples);
  state.counters["cpu_s"] = process_cpu_seconds() - cpu0;
}
BENCHMARK(BM_EvaluateNuScenesSizedVal)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
