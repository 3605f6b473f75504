// bench_video: a 1920x1080 side-by-side forecast video of a whole generated 40-frame scene,
// rendered (GL or Embree), composed and encoded to H.264, as `occ video` does it; and its parts
// (one panel render, composing one frame). fps = video frames per wall-clock second;
// cpu_ms_per_frame = process CPU (all threads) per frame, the figure that holds on a busy machine
// (an idle 2-core machine reaches at most 2000 / cpu_ms_per_frame fps).
//   build-*/bin/bench_video [--benchmark_filter=GL]   (OCC_BENCH_KEEP=dir keeps the videos)
// The dataset and a forecast for every frame are generated once into build-*/bench_data/.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/resource.h>
#include <unistd.h>

#include "analysis/baselines.h"
#include "analysis/forecast_io.h"
#include "views/video.h"
#include "exports/video_compositor.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using namespace occ;
using views::VideoLayout;

namespace {

struct Fixture {
  fs::path root, data, forecast, out;
  std::string scene;
};

// One 40-frame scene and a warp forecast from every frame (so every video frame has one), made
// once into the build folder (atomically) and reused by later runs.
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture fx;
    fx.root = fs::path(OCC_BINARY_DIR) / "bench_data" / "video_scene40_v1";
    fx.data = fx.root / "data";
    fx.forecast = fx.root / "forecast_warp";
    const char* keep = std::getenv("OCC_BENCH_KEEP");
    fx.out = keep ? fs::path(keep) : fs::temp_directory_path();
    if (!fs::exists(fx.root / "complete")) {
      const fs::path tmp = fx.root.string() + ".tmp." + std::to_string(::getpid());
      fs::remove_all(tmp);
      GeneratorOptions gen;
      gen.scenes = 1;
      gen.frames = 40;
      gen.seed = 7;
      gen.val_ratio = 1.0;
      gen.lidar_mask = false;
      const Dataset ds = generate_dataset(gen, tmp / "data");
      const Scene& scene = ds.scenes.at(0);
      BaselineOptions opt;
      opt.method = BaselineMethod::Warp;
      for (int n = 0; n < int(scene.frames.size()); ++n) {
        const OccupancyGrid last =
            read_labels_npz(frame_labels_path(tmp / "data", scene, scene.frames[size_t(n)]));
        write_forecast(tmp / "forecast_warp", baseline_forecast(scene, n, last, opt));
      }
      ForecastManifest m;
      m.method = "warp";
      write_forecast_manifest(tmp / "forecast_warp", m);
      std::ofstream(tmp / "complete") << "ok\n";
      fs::create_directories(fx.root.parent_path());
      std::error_code ec;
      fs::rename(tmp, fx.root, ec);
      if (ec) fs::remove_all(tmp);
    }
    fx.scene = read_dataset(fx.data).scenes.at(0).name;
    return fx;
  }();
  return f;
}

// CPU time of the whole process (all threads), ms: with other jobs on the machine, wall time
// alone says little.
double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

void run(benchmark::State& state, Backend backend, const char* name, VideoLayout layout,
         const char* view = "chase") {
  const Fixture& fx = fixture();
  views::VideoJob job;
  job.data = fx.data;
  job.scene = fx.scene;
  job.forecasts = {fx.forecast};
  job.layout = layout;
  job.walk = views::VideoWalk::Rolling;
  job.horizon_steps = 1;  // a forecast for every frame but the first
  job.backend = backend;
  job.camera.view = view;
  job.video.preset = state.range(0) ? "veryfast" : "ultrafast";
  job.output = fx.out / (std::string("bench_") + name + ".mp4");
  views::VideoResult r;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) r = views::make_video(job);
  state.counters["cpu_ms_per_frame"] = (process_cpu_ms() - cpu0) / r.frames;
  state.counters["frames"] = double(r.frames);
  state.counters["fps"] = r.frames / r.seconds;
  state.counters["render_ms"] = r.render_ms / r.frames;
  state.counters["compose_ms"] = r.compose_ms / r.frames;
  state.counters["encode_ms"] = r.encode_ms / r.frames;
  state.counters["load_ms"] = r.load_ms / r.frames;
}

void BM_SideBySide1080p_GL(benchmark::State& s) { run(s, Backend::GL, "gl", VideoLayout::SideBySide); }
void BM_Triple1080p_GL(benchmark::State& s) { run(s, Backend::GL, "gl_triple", VideoLayout::Triple); }
void BM_SideBySide1080p_GL_Bev(benchmark::State& s) {
  run(s, Backend::GL, "gl_bev", VideoLayout::SideBySide, "bev");
}
void BM_SideBySide1080p_Embree(benchmark::State& s) {
  run(s, Backend::Embree, "embree", VideoLayout::SideBySide);
}

// The pieces on their own: one 958x~950 panel render, and composing a side-by-side frame.
void BM_RenderPanel_GL(benchmark::State& state) {
  const bool shadows = state.range(0) != 0, edges = state.range(1) != 0;
  const Fixture& fx = fixture();
  const Dataset ds = read_dataset(fx.data);
  const Scene& scene = ds.scenes.at(0);
  RenderScene rs;
  rs.grid = read_labels_npz(frame_labels_path(fx.data, scene, scene.frames[20]));
  rs.outputs.depth = rs.outputs.class_id = false;
  rs.light.shadows = shadows;
  rs.quality.voxel_edges = edges;
  const Camera cam = camera_preset("chase", rs.grid.spec, 956, 944);
  auto renderer = create_renderer(Backend::GL);
  renderer->render(rs, cam);  // context and shaders
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) benchmark::DoNotOptimize(renderer->render(rs, cam).color.pixels.data());
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / double(state.iterations());
}

void BM_ComposeSideBySide1080p(benchmark::State& state) {
  VideoCompositor c(1920, 1080, 2, PanelArrangement::Row,
                    class_legend_items({0, 1, 2, 3, 4, 7, 11, 12, 13, 14, 15, 16}, Palette::OccWorld));
  std::vector<ImageRGBA> panels;
  for (int i = 0; i < 2; ++i) panels.emplace_back(c.panel(i).w, c.panel(i).h, 0x87b5e0ffu);
  std::vector<PanelOverlay> o(2);
  o[0].title = "Ground truth";
  o[0].caption = "ego 8.2 m/s, go straight";
  o[1].title = "warp";
  o[1].caption = "mIoU 31.2  IoU 52.8";
  o[1].note = "+0.5 s ahead, made at 9.5 s";
  FrameOverlay f;
  f.heading = "scene-0000";
  f.subheading = "frame 21 / 40";
  f.time_label = "t = 10.0 s";
  f.timeline_steps = 40;
  f.timeline_history = 40;
  f.timeline_current = 20;
  ImageRGBA out;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) c.compose({&panels[0], &panels[1]}, o, f, out);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / double(state.iterations());
}

}  // namespace

BENCHMARK(BM_RenderPanel_GL)->ArgNames({"shadows", "edges"})->Args({1, 1})->Args({0, 1})->Args({1, 0})->Args({0, 0})->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ComposeSideBySide1080p)->Unit(benchmark::kMillisecond)->MinTime(1.0);
// Arg: x264 preset, 0 = ultrafast (the occ video default), 1 = veryfast.
BENCHMARK(BM_SideBySide1080p_GL)->ArgName("veryfast")->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_SideBySide1080p_GL_Bev)->ArgName("veryfast")->Arg(0)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Triple1080p_GL)->ArgName("veryfast")->Arg(0)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_SideBySide1080p_Embree)->ArgName("veryfast")->Arg(0)->Unit(benchmark::kSecond)->Iterations(1);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
