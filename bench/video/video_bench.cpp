// bench_video: a 1920x1080 side-by-side forecast video of a whole generated 40-frame scene,
// rendered (GL or Embree), composed and encoded to H.264, as `occ video` does it.
//   build-*/bin/bench_video [--benchmark_filter=GL]   (OCC_BENCH_KEEP=dir keeps the videos)
// The dataset and a forecast for every frame are generated once into a temporary folder.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include "analysis/baselines.h"
#include "analysis/forecast_io.h"
#include "app/video_pipeline.h"
#include "exports/video_compositor.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using namespace occ;
using app::VideoLayout;

namespace {

struct Fixture {
  fs::path root, data, forecast, out;
  std::string scene;
};

// One 40-frame scene and a warp forecast from every frame (so every video frame has one).
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture fx;
    fx.root = fs::temp_directory_path() / ("occ_bench_video_" + std::to_string(::getpid()));
    fx.data = fx.root / "data";
    fx.forecast = fx.root / "forecast_warp";
    const char* keep = std::getenv("OCC_BENCH_KEEP");
    fx.out = keep ? fs::path(keep) : fx.root;
    GeneratorOptions gen;
    gen.scenes = 1;
    gen.frames = 40;
    gen.seed = 7;
    gen.val_ratio = 1.0;
    gen.lidar_mask = false;
    const Dataset ds = generate_dataset(gen, fx.data);
    const Scene& scene = ds.scenes.at(0);
    fx.scene = scene.name;
    BaselineOptions opt;
    opt.method = BaselineMethod::Warp;
    for (int n = 0; n < int(scene.frames.size()); ++n) {
      const OccupancyGrid last = read_labels_npz(frame_labels_path(fx.data, scene, scene.frames[size_t(n)]));
      write_forecast(fx.forecast, baseline_forecast(scene, n, last, opt));
    }
    ForecastManifest m;
    m.method = "warp";
    m.dataset = fx.data.string();
    write_forecast_manifest(fx.forecast, m);
    return fx;
  }();
  return f;
}

void run(benchmark::State& state, Backend backend, const char* name, VideoLayout layout) {
  const Fixture& fx = fixture();
  app::VideoJob job;
  job.data = fx.data;
  job.scene = fx.scene;
  job.forecasts = {fx.forecast};
  job.layout = layout;
  job.walk = app::VideoWalk::Rolling;
  job.horizon_steps = 1;  // a forecast for every frame but the first
  job.backend = backend;
  job.video.preset = "ultrafast";
  job.output = fx.out / (std::string("bench_") + name + ".mp4");
  app::VideoResult r;
  for (auto _ : state) r = app::make_video(job);
  state.counters["frames"] = double(r.frames);
  state.counters["fps"] = r.frames / r.seconds;
  state.counters["render_ms"] = r.render_ms / r.frames;
  state.counters["compose_ms"] = r.compose_ms / r.frames;
  state.counters["encode_ms"] = r.encode_ms / r.frames;
  state.counters["load_ms"] = r.load_ms / r.frames;
}

void BM_SideBySide1080p_GL(benchmark::State& s) { run(s, Backend::GL, "gl", VideoLayout::SideBySide); }
void BM_Triple1080p_GL(benchmark::State& s) { run(s, Backend::GL, "gl_triple", VideoLayout::Triple); }
void BM_SideBySide1080p_Embree(benchmark::State& s) {
  run(s, Backend::Embree, "embree", VideoLayout::SideBySide);
}

// The pieces on their own: one 958x~950 panel render, and composing a side-by-side frame.
void BM_RenderPanel_GL(benchmark::State& state) {
  const Fixture& fx = fixture();
  const Dataset ds = read_dataset(fx.data);
  const Scene& scene = ds.scenes.at(0);
  RenderScene rs;
  rs.grid = read_labels_npz(frame_labels_path(fx.data, scene, scene.frames[20]));
  rs.outputs.depth = rs.outputs.class_id = false;
  const Camera cam = camera_preset("chase", rs.grid.spec, 956, 944);
  auto renderer = create_renderer(Backend::GL);
  renderer->render(rs, cam);  // context and shaders
  for (auto _ : state) benchmark::DoNotOptimize(renderer->render(rs, cam).color.pixels.data());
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
  for (auto _ : state) c.compose({&panels[0], &panels[1]}, o, f, out);
}

}  // namespace

BENCHMARK(BM_RenderPanel_GL)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ComposeSideBySide1080p)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_SideBySide1080p_GL)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Triple1080p_GL)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_SideBySide1080p_Embree)->Unit(benchmark::kSecond)->Iterations(1);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all(fs::temp_directory_path() / ("occ_bench_video_" + std::to_string(::getpid())), ec);
  return 0;
}
