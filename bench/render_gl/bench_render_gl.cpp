// GL backend frame times, whole render() calls (scene geometry, passes and read-back): 1920x1080
// chase with shadows (the 20 ms target) on a generated frame (~9.8% occupied, 8.6k greedy
// triangles, like the probe's "realistic full frame") and on the real Occ3D sample (6%
// occupied but noisy: 57.7k greedy triangles); with and without the id buffers, shadows, MSAA.
// `process_cpu_ms` is CPU time of all threads (llvmpipe's too) per frame: on a shared machine
// it is steadier than wall time.
// Run: build-gl/bin/bench_render_gl [--benchmark_filter=Chase]
// OCC_BENCH_PNG_DIR=<folder> also writes each benchmark's warm-up frame there, to look at what
// was timed.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>

#include "exports/png.h"

#include "render/renderer.h"
#include "scenes/error.h"
#include "scenes/generator.h"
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

const OccupancyGrid& generated_grid() {
  static const OccupancyGrid grid = [] {
    GeneratorOptions options;
    options.scenes = 1;
    options.frames = 2;
    options.lidar_mask = false;
    options.camera_mask = false;
    return generate_scene(options, 0).grids[1];
  }();
  return grid;
}

Renderer& gl_renderer() {
  static std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL);
  return *renderer;
}

struct Setup {
  bool generated = true, shadows = true, buffers = false;
  int supersample = 1;
};

RenderScene make_scene(const Setup& setup) {
  RenderScene scene;
  scene.grid = setup.generated ? generated_grid() : sample_grid();
  scene.quality.supersample = setup.supersample;
  scene.light.shadows = setup.shadows;
  scene.outputs.class_id = setup.buffers;
  scene.outputs.depth = setup.buffers;
  TrajectoryOverlay trajectory;
  for (int t = 1; t <= 6; ++t) trajectory.points.emplace_back(2.6f * t, 0.05f * t * t);
  scene.trajectories.push_back(trajectory);
  return scene;
}

void render_view(benchmark::State& state, const char* view, const Setup& setup) {
  const int width = int(state.range(0)), height = int(state.range(1));
  const RenderScene scene = make_scene(setup);
  const Camera camera = camera_preset(view, scene.grid.spec, width, height);
  // Warm-up: llvmpipe compiles shader variants lazily.
  const RenderOutput warm_up = gl_renderer().render(scene, camera);
  if (const char* dir = std::getenv("OCC_BENCH_PNG_DIR")) {
    const std::string name =
        std::string(setup.generated ? "generated_" : "sample_") + view + "_" +
        std::to_string(width) + "x" + std::to_string(height) + (setup.shadows ? "" : "_noshadows") +
        (setup.buffers ? "_buffers" : "") + (setup.supersample > 1 ? "_ssaa" : "");
    write_png(std::filesystem::path(dir) / (name + ".png"), warm_up.color);
  }
  double total_ms = 0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    RenderOutput out = gl_renderer().render(scene, camera);
    benchmark::DoNotOptimize(out.color.pixels.data());
    total_ms += out.milliseconds;
  }
  const double iterations = double(state.iterations());
  state.counters["render_ms"] = total_ms / iterations;
  state.counters["process_cpu_ms"] =
      1000.0 * double(std::clock() - cpu_start) / CLOCKS_PER_SEC / iterations;
}

void BM_ChaseShadows(benchmark::State& s) {
  render_view(s, "chase", {});
}
void BM_ChaseShadowsWithBuffers(benchmark::State& s) {
  render_view(s, "chase", {true, true, true, 1});
}
void BM_ChaseNoShadows(benchmark::State& s) {
  render_view(s, "chase", {true, false, false, 1});
}
void BM_ChaseShadowsMsaa(benchmark::State& s) {
  render_view(s, "chase", {true, true, false, 2});
}
void BM_SampleChaseShadows(benchmark::State& s) {
  render_view(s, "chase", {false, true, false, 1});
}
void BM_SampleChaseNoShadows(benchmark::State& s) {
  render_view(s, "chase", {false, false, false, 1});
}
void BM_SampleChaseShadowsWithBuffers(benchmark::State& s) {
  render_view(s, "chase", {false, true, true, 1});
}
void BM_Overview(benchmark::State& s) {
  render_view(s, "overview", {});
}
void BM_Front(benchmark::State& s) {
  render_view(s, "front", {});
}
void BM_Bev(benchmark::State& s) {
  render_view(s, "bev", {});
}

#define OCC_GL_BENCH(fn, w, h) \
  BENCHMARK(fn)->Args({w, h})->Unit(benchmark::kMillisecond)->UseRealTime()
OCC_GL_BENCH(BM_ChaseShadows, 1920, 1080);
OCC_GL_BENCH(BM_ChaseShadowsWithBuffers, 1920, 1080);
OCC_GL_BENCH(BM_ChaseNoShadows, 1920, 1080);
OCC_GL_BENCH(BM_ChaseShadowsMsaa, 1920, 1080);
OCC_GL_BENCH(BM_SampleChaseShadows, 1920, 1080);
OCC_GL_BENCH(BM_SampleChaseShadowsWithBuffers, 1920, 1080);
OCC_GL_BENCH(BM_Overview, 1920, 1080);
OCC_GL_BENCH(BM_Front, 1920, 1080);
OCC_GL_BENCH(BM_Bev, 1080, 1080);
OCC_GL_BENCH(BM_ChaseShadows, 960, 540);
// Tiny frames: what the geometry costs (vertex shading, clipping, binning) without the pixels.
OCC_GL_BENCH(BM_SampleChaseShadows, 96, 54);
OCC_GL_BENCH(BM_SampleChaseNoShadows, 96, 54);
OCC_GL_BENCH(BM_ChaseShadows, 96, 54);
OCC_GL_BENCH(BM_ChaseNoShadows, 96, 54);

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
