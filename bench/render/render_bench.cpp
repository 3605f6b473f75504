// Renderer benchmarks on the real Occ3D sample (a full 200x200x16 frame): voxel mesh build,
// Embree 1920x1080 chase (shadows, with the BVH reused or rebuilt; no shadows; shadows + AO;
// SSAA 2x2), overview, BEV 1080x1080, PNG write of a 1080p frame.
// Run: build/bin/render_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <filesystem>

#include "exports/png.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "scenes/classes.h"
#include "scenes/occ3d_io.h"
#include "scenes/voxel_mesh.h"

namespace occ {
namespace {

const OccupancyGrid& sample() {
  static const OccupancyGrid grid =
      read_labels_npz(std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz");
  return grid;
}

Renderer& embree() {
  static auto r = create_renderer(Backend::Embree);
  return *r;
}

void BM_VoxelMeshGreedy(benchmark::State& state) {
  for (auto _ : state) {
    VoxelMesh m = build_voxel_mesh(sample());
    benchmark::DoNotOptimize(m.indices.data());
    state.counters["triangles"] = double(m.triangle_count());
  }
}
BENCHMARK(BM_VoxelMeshGreedy)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxelMeshPerFace(benchmark::State& state) {
  VoxelMeshOptions o;
  o.greedy = false;
  for (auto _ : state) {
    VoxelMesh m = build_voxel_mesh(sample(), o);
    benchmark::DoNotOptimize(m.indices.data());
    state.counters["triangles"] = double(m.triangle_count());
  }
}
BENCHMARK(BM_VoxelMeshPerFace)->Unit(benchmark::kMillisecond);

// `new_mesh`: every frame's grid differs from the last (one voxel in a far corner toggles), so
// the renderer rebuilds its BVH each frame as in a forecast video; otherwise consecutive frames
// share the mesh and the BVH is reused (orbits, several views of one frame).
void render_loop(benchmark::State& state, const char* view, int w, int h, bool shadows, bool ao,
                 int ss, bool new_mesh = false) {
  RenderScene scene;
  scene.grid = sample();
  scene.light.shadows = shadows;
  scene.quality.ambient_occlusion = ao;
  scene.quality.supersample = ss;
  scene.trajectories.push_back(TrajectoryOverlay{});
  scene.trajectories.back().points = {{2, 0},    {4.5f, 0.2f}, {7, 0.5f},
                                      {9.5f, 1}, {12, 1.6f},   {14.5f, 2.4f}};
  const Camera cam = camera_preset(view, scene.grid.spec, w, h);
  const GridSpec& spec = scene.grid.spec;
  uint8_t& corner = scene.grid.at(spec.nx - 1, spec.ny - 1, spec.nz - 1);
  const uint8_t corner_label = corner;
  const uint8_t toggled = corner_label == kFree ? uint8_t(16) : kFree;  // vegetation <-> free
  int64_t frame = 0;
  for (auto _ : state) {
    if (new_mesh) corner = (++frame % 2) ? toggled : corner_label;
    RenderOutput out = embree().render(scene, cam);
    benchmark::DoNotOptimize(out.color.pixels.data());
  }
  state.counters["Mpix/s"] =
      benchmark::Counter(double(w) * h * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}

void BM_EmbreeChase1080p_Shadows(benchmark::State& s) {
  render_loop(s, "chase", 1920, 1080, true, false, 1);
}
void BM_EmbreeChase1080p_Shadows_NewMesh(benchmark::State& s) {
  render_loop(s, "chase", 1920, 1080, true, false, 1, /*new_mesh=*/true);
}
void BM_EmbreeChase1080p_NoShadows(benchmark::State& s) {
  render_loop(s, "chase", 1920, 1080, false, false, 1);
}
void BM_EmbreeChase1080p_ShadowsAO(benchmark::State& s) {
  render_loop(s, "chase", 1920, 1080, true, true, 1);
}
void BM_EmbreeOverview1080p_Shadows(benchmark::State& s) {
  render_loop(s, "overview", 1920, 1080, true, false, 1);
}
void BM_EmbreeChase1080p_SSAA2(benchmark::State& s) {
  render_loop(s, "chase", 1920, 1080, true, false, 2);
}
void BM_Bev1080(benchmark::State& s) {
  render_loop(s, "bev", 1080, 1080, false, false, 1);
}
BENCHMARK(BM_EmbreeChase1080p_Shadows)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeChase1080p_Shadows_NewMesh)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeChase1080p_NoShadows)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeChase1080p_ShadowsAO)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeOverview1080p_Shadows)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeChase1080p_SSAA2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Bev1080)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WritePng1080p(benchmark::State& state) {
  RenderScene scene;
  scene.grid = sample();
  const Camera cam = camera_preset("chase", scene.grid.spec, 1920, 1080);
  const RenderOutput out = embree().render(scene, cam);
  const auto path = std::filesystem::temp_directory_path() / "occ_render_bench.png";
  for (auto _ : state) write_png(path, out.color);
  state.counters["bytes"] = double(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_WritePng1080p)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
