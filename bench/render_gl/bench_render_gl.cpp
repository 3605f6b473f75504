// GL backend frame times on the real Occ3D sample (a full 200x200x16 frame): 1920x1080 chase
// with shadows (the 20 ms target), without the id pass, without shadows, and the other presets.
// Run: build-gl/bin/bench_render_gl [--benchmark_filter=Chase]
#include <benchmark/benchmark.h>

#include <filesystem>

#include "render/renderer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {

const OccupancyGrid& sample_grid() {
  static const OccupancyGrid grid = [] {
    const std::filesystem::path path =
        std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
    return read_labels_npz(path);
  }();
  return grid;
}

Renderer& gl_renderer() {
  static std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL);
  return *renderer;
}

RenderScene sample_scene(bool shadows, bool buffers) {
  RenderScene scene;
  scene.grid = sample_grid();
  scene.light.shadows = shadows;
  scene.outputs.class_id = buffers;
  scene.outputs.depth = buffers;
  TrajectoryOverlay trajectory;
  for (int t = 1; t <= 6; ++t) trajectory.points.emplace_back(2.6f * t, 0.05f * t * t);
  scene.trajectories.push_back(trajectory);
  return scene;
}

void render_view(benchmark::State& state, const char* view, bool shadows, bool buffers) {
  const int width = int(state.range(0)), height = int(state.range(1));
  const RenderScene scene = sample_scene(shadows, buffers);
  const Camera camera = camera_preset(view, scene.grid.spec, width, height);
  gl_renderer().render(scene, camera);  // warm-up: llvmpipe compiles shader variants lazily
  double total_ms = 0;
  for (auto _ : state) {
    RenderOutput out = gl_renderer().render(scene, camera);
    benchmark::DoNotOptimize(out.color.pixels.data());
    total_ms += out.milliseconds;
  }
  state.counters["render_ms"] = total_ms / double(state.iterations());
}

void BM_ChaseShadows(benchmark::State& s) { render_view(s, "chase", true, false); }
void BM_ChaseShadowsWithBuffers(benchmark::State& s) { render_view(s, "chase", true, true); }
void BM_ChaseNoShadows(benchmark::State& s) { render_view(s, "chase", false, false); }
void BM_Overview(benchmark::State& s) { render_view(s, "overview", true, false); }
void BM_Front(benchmark::State& s) { render_view(s, "front", true, false); }
void BM_Bev(benchmark::State& s) { render_view(s, "bev", true, false); }

BENCHMARK(BM_ChaseShadows)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChaseShadowsWithBuffers)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChaseNoShadows)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Overview)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Front)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Bev)->Args({1080, 1080})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
