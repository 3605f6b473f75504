// The studio's exports against the commands: each export of a view is planned as the library job
// of `occ render/figure/video/export-mesh`, and running that command line (ExportJob::command())
// with the real `occ` executable writes the same file: byte-identical for the figure, the MP4
// and the GLB, pixel-identical for the PNG. Also the background worker's progress.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "exports/png.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "studio/exports.h"
#include "studio/panel_scene.h"
#include "studio/studio_data.h"
#include "studio/view_state.h"
#include "studio_world.h"

namespace occ::studio {
namespace {

namespace fs = std::filesystem;

fs::path out_dir() {
  const fs::path d = fs::path(OCC_BINARY_DIR) / "test_data" / "studio_exports";
  fs::create_directories(d);
  return d;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `occ` with the job's command line, the output redirected to `cli_output`.
void run_cli(const ExportJob& job, const fs::path& cli_output) {
  ASSERT_TRUE(fs::exists(OCC_EXECUTABLE)) << "occ is not built at " << OCC_EXECUTABLE;
  std::string cmd = quoted(OCC_EXECUTABLE);
  for (const std::string& a : job.command())
    cmd += " " + quoted(a == job.output.string() ? cli_output.string() : a);
  cmd += " > " + quoted((out_dir() / "cli.log").string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream log(out_dir() / "cli.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  ASSERT_EQ(rc, 0) << cmd << "\n" << text;
}

std::string bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void expect_same_pixels(const ImageRGBA& a, const ImageRGBA& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_TRUE(a.pixels == b.pixels) << compare_images(a, b, 0).differing_pixels << " pixels differ";
}

struct View {
  std::shared_ptr<StudioData> data;
  ViewState state;
  View(bool forecasts) {
    const auto& w = test::studio_world();
    data = StudioData::open(w.data,
                            forecasts ? std::vector<fs::path>{w.copy} : std::vector<fs::path>{});
    select_scene(state, *data, 1);
    set_frame(state, *data, 4);
    state.horizon = 2;
    state.camera.apply_preset("chase", GridSpec::occ3d(), 0.0f, 320, 180);
  }
  // Plans and runs an export on this thread; returns the job.
  ExportJob run(ExportKind kind, const std::string& name) {
    ExportJob job =
        plan_export(kind, state, *data, 320, 180, GlContextKind::Auto, out_dir() / name);
    std::unique_ptr<Renderer> renderer;
    double last = -1;
    run_export(
        job, [&](double p) { last = p; }, nullptr, renderer);
    EXPECT_EQ(last, 1.0);
    return job;
  }
};

TEST(StudioExports, PngOfATruthViewIsOccRender) {
  View v(false);
  const ExportJob job = v.run(ExportKind::Png, "studio-chase.png");
  run_cli(job, out_dir() / "cli-chase.png");
  expect_same_pixels(read_png(job.output), read_png(out_dir() / "cli-chase.png"));
}

TEST(StudioExports, PngOfAnOrbitedZoomedViewWithHiddenClassesIsOccRender) {
  View v(false);
  v.state.camera.orbit(40, -25);
  v.state.camera.zoom(2);
  v.state.visible[size_t(*class_id("vegetation"))] = false;
  v.state.visible[size_t(*class_id("building"))] = false;
  v.state.shadows = false;
  const ExportJob job = v.run(ExportKind::Png, "studio-orbit.png");
  ASSERT_EQ(job.render.camera.view, "custom");
  run_cli(job, out_dir() / "cli-orbit.png");
  expect_same_pixels(read_png(job.output), read_png(out_dir() / "cli-orbit.png"));

  // A zoomed bev stays orthographic: --ortho and --clip carry it.
  View b(false);
  b.state.camera.apply_preset("bev", GridSpec::occ3d(), 0.0f, 320, 180);
  b.state.camera.zoom(3);
  const ExportJob bev = b.run(ExportKind::Png, "studio-bev-zoom.png");
  ASSERT_TRUE(bev.render.camera.ortho_height.has_value());
  run_cli(bev, out_dir() / "cli-bev-zoom.png");
  expect_same_pixels(read_png(bev.output), read_png(out_dir() / "cli-bev-zoom.png"));
}

TEST(StudioExports, PngOfTheForecastViewStartsWithOccRendersTruth) {
  View v(true);
  const ExportJob job = v.run(ExportKind::Png, "studio-three.png");
  ASSERT_EQ(job.other_panels.size(), 2u);  // forecast and diff beside the truth
  const ImageRGBA sheet = read_png(job.output);
  EXPECT_EQ(sheet.width, 3 * 320 + 2 * 4);
  run_cli(job, out_dir() / "cli-three.png");
  const ImageRGBA truth = read_png(out_dir() / "cli-three.png");
  ASSERT_EQ(truth.width, 320);
  ImageRGBA left(320, 180);
  for (int y = 0; y < 180; ++y) std::copy(sheet.at(0, y), sheet.at(0, y) + 320 * 4, left.at(0, y));
  expect_same_pixels(left, truth);
}

TEST(StudioExports, FigureSvgIsOccFigure) {
  View v(true);
  const ExportJob job = v.run(ExportKind::FigureSvg, "studio-figure.svg");
  EXPECT_EQ(job.figure.reference.substr(job.figure.reference.rfind(':')), ":2");  // 4 - 2
  run_cli(job, out_dir() / "cli-figure.svg");
  const std::string a = bytes(job.output), b = bytes(out_dir() / "cli-figure.svg");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the studio's figure differs from occ figure's";
}

TEST(StudioExports, VideoIsOccVideo) {
  View v(true);
  v.state.camera.orbit(-30, 10);
  const ExportJob job = v.run(ExportKind::Video, "studio-video.mp4");
  EXPECT_EQ(job.video.layout, views::VideoLayout::Triple);
  run_cli(job, out_dir() / "cli-video.mp4");
  const std::string a = bytes(job.output), b = bytes(out_dir() / "cli-video.mp4");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the studio's MP4 differs from occ video's";
}

TEST(StudioExports, GlbIsOccExportMesh) {
  View v(false);
  const ExportJob job = v.run(ExportKind::Gltf, "studio-frame.glb");
  run_cli(job, out_dir() / "cli-frame.glb");
  const std::string a = bytes(job.output), b = bytes(out_dir() / "cli-frame.glb");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b);
}

TEST(StudioExports, SingleLabelsFileHasNoFigureOrVideo) {
  const fs::path sample = fs::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";
  ASSERT_TRUE(fs::exists(sample)) << sample;  // a real frame: must not be skipped
  auto data = StudioData::open(sample, {});
  ViewState state;
  select_scene(state, *data, 0);
  EXPECT_NE(export_unavailable(ExportKind::Video, state, *data), "");
  EXPECT_NE(export_unavailable(ExportKind::FigurePdf, state, *data), "");
  EXPECT_EQ(export_unavailable(ExportKind::Gltf, state, *data), "");
  EXPECT_THROW(plan_export(ExportKind::Video, state, *data, 64, 64, GlContextKind::Auto,
                           out_dir() / "none.mp4"),
               Error);
  const ExportJob job = plan_export(ExportKind::Png, state, *data, 64, 64, GlContextKind::Auto,
                                    out_dir() / "single.png");
  EXPECT_EQ(job.render.frame, sample.string());
}

// A labels.npz of a dataset opened on its own keeps its frame record: the studio draws its ego
// path, and its PNG is `occ render FILE` (which finds the same record).
TEST(StudioExports, LabelsFileInsideADatasetIsOccRender) {
  const auto& w = test::studio_world();
  const Dataset ds = read_dataset(w.data);
  const Scene& sc = ds.scenes.at(1);
  const fs::path labels = frame_labels_path(ds.root, sc, sc.frames.at(4));
  auto data = StudioData::open(labels, {});
  ASSERT_TRUE(data->single_file());
  EXPECT_EQ(data->dataset().scenes.at(0).name, sc.name);
  ViewState state;
  select_scene(state, *data, 0);
  const std::optional<RenderScene> truth = panel_scene(state, PanelSpec{}, *data);
  ASSERT_TRUE(truth.has_value());
  EXPECT_EQ(truth->trajectories.size(), 1u) << "the frame's ego path";
  state.camera.apply_preset("chase", GridSpec::occ3d(), 0.0f, 320, 180);
  const ExportJob job = plan_export(ExportKind::Png, state, *data, 320, 180, GlContextKind::Auto,
                                    out_dir() / "studio-single.png");
  EXPECT_EQ(job.render.frame, labels.string());
  std::unique_ptr<Renderer> renderer;
  run_export(
      job, [](double) {}, nullptr, renderer);
  run_cli(job, out_dir() / "cli-single.png");
  expect_same_pixels(read_png(job.output), read_png(out_dir() / "cli-single.png"));
}

TEST(StudioExports, WorkerRunsInTheBackgroundWithProgress) {
  View v(true);
  std::atomic<int> wakes{0};
  ExportWorker worker([&]() { ++wakes; });
  auto ticket = worker.submit(plan_export(ExportKind::FigurePdf, v.state, *v.data, 320, 180,
                                          GlContextKind::Auto, out_dir() / "worker.pdf"),
                              "worker.pdf");
  const auto t0 = std::chrono::steady_clock::now();
  while (!ticket->finished.load() &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(ticket->finished.load());
  EXPECT_EQ(ticket->error, "");
  EXPECT_EQ(ticket->progress.load(), 1.0);
  EXPECT_GT(wakes.load(), 2);  // progress steps and the end
  EXPECT_EQ(bytes(out_dir() / "worker.pdf").substr(0, 5), "%PDF-");
}

// Closing the studio cancels the export in progress (between panels, before anything is
// written) and drops the queued ones.
TEST(StudioExports, ClosingTheWorkerCancelsAndDropsExports) {
  View v(true);
  ExportJob big = plan_export(ExportKind::FigurePdf, v.state, *v.data, 320, 180,
                              GlContextKind::Auto, out_dir() / "cancelled.pdf");
  big.figure.dpi = 600;  // ~80 large panels: far longer than the test waits
  ExportJob queued = plan_export(ExportKind::Gltf, v.state, *v.data, 320, 180, GlContextKind::Auto,
                                 out_dir() / "dropped.glb");
  fs::remove(big.output);
  fs::remove(queued.output);
  std::shared_ptr<ExportTicket> first, second;
  const auto t0 = std::chrono::steady_clock::now();
  {
    ExportWorker worker([]() {});
    first = worker.submit(big, "cancelled.pdf");
    second = worker.submit(queued, "dropped.glb");
    while (first->progress.load() == 0 &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_GT(first->progress.load(), 0.0) << "the figure never started";
  }
  EXPECT_TRUE(first->finished.load());
  EXPECT_NE(first->error.find("cancelled"), std::string::npos) << first->error;
  EXPECT_FALSE(second->finished.load());
  EXPECT_FALSE(fs::exists(big.output));
  EXPECT_FALSE(fs::exists(queued.output));
}

}  // namespace
}  // namespace occ::studio
