// The `occ video` pipeline end to end on a small generated scene: every layout and walk gives
// the expected frame count and size; bad input is a clear error naming the file, and leaves no
// output behind.
#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include "analysis/baselines.h"
#include "analysis/forecast_io.h"
#include "views/video.h"
#include "exports/png.h"
#include "error_of.h"
#include "probe.h"
#include "temp_cleanup.h"
#include "scenes/error.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using namespace occ;
using occ::views::VideoJob;
using occ::views::VideoLayout;
using occ::views::VideoWalk;
using occ::test::have_tool;
using occ::test::probe_video;

namespace {

[[maybe_unused]] ::testing::Environment* const kCleanup =
    ::testing::AddGlobalTestEnvironment(new occ::test::ScratchCleanup("occ_video_cmd_test_"));

constexpr int kFrames = 12;

struct World {
  fs::path root, data, copy, warp;
  std::string scene;
};

// One 12-frame scene; copy and warp forecasts from every frame. CTest runs each test in its own
// process, so the world is built once into the build folder (atomically: a temporary folder
// renamed into place) and reused by the others.
const World& world() {
  static const World w = [] {
    World x;
    x.root = fs::path(OCC_BINARY_DIR) / "test_data" / "video_world_v1";
    x.data = x.root / "data";
    x.copy = x.root / "copy";
    x.warp = x.root / "warp";
    if (!fs::exists(x.root / "complete")) {
      const fs::path tmp = x.root.string() + ".tmp." + std::to_string(::getpid());
      fs::remove_all(tmp);
      GeneratorOptions gen;
      gen.scenes = 1;
      gen.frames = kFrames;
      gen.seed = 3;
      gen.val_ratio = 1.0;
      gen.lidar_mask = false;
      const Dataset ds = generate_dataset(gen, tmp / "data");
      const Scene& scene = ds.scenes.at(0);
      for (auto [method, dir] :
           {std::pair{BaselineMethod::Copy, "copy"}, {BaselineMethod::Warp, "warp"}}) {
        BaselineOptions opt;
        opt.method = method;
        for (int n = 0; n < kFrames; ++n) {
          const OccupancyGrid last =
              read_labels_npz(frame_labels_path(tmp / "data", scene, scene.frames[size_t(n)]));
          write_forecast(tmp / dir, baseline_forecast(scene, n, last, opt));
        }
        ForecastManifest m;
        m.method = dir;
        write_forecast_manifest(tmp / dir, m);
      }
      std::ofstream(tmp / "complete") << "ok\n";
      std::error_code ec;
      fs::create_directories(x.root.parent_path());
      fs::rename(tmp, x.root, ec);  // another test process may have won the race: fine
      if (ec) fs::remove_all(tmp);
    }
    // The info file records the root it was written to; read the scene name from it here.
    x.scene = read_dataset(x.data).scenes.at(0).name;
    return x;
  }();
  return w;
}

VideoJob small_job(const fs::path& out) {
  const World& w = world();
  VideoJob job;
  job.data = w.data;
  job.scene = w.scene;
  job.forecasts = {w.warp};
  job.width = 320;
  job.height = 180;
  job.output = out;
  job.backend = backend_available(Backend::GL) ? Backend::GL : Backend::Embree;
  job.video.preset = "ultrafast";
  return job;
}

fs::path out_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("occ_video_cmd_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using occ::test::error_of;

}  // namespace

TEST(VideoCommand, SideBySideRollingMp4HasOneFramePerSceneFrame) {
  const fs::path dir = out_dir("sbs");
  VideoJob job = small_job(dir / "sbs.mp4");
  int64_t last_done = 0;
  job.progress = [&](int64_t done, int64_t total) {
    EXPECT_EQ(total, kFrames);
    EXPECT_EQ(done, last_done + 1);
    last_done = done;
  };
  const views::VideoResult r = views::make_video(job);
  EXPECT_EQ(r.frames, kFrames);
  EXPECT_EQ(last_done, kFrames);
  ASSERT_TRUE(fs::exists(dir / "sbs.mp4"));
  if (!have_tool("ffprobe")) GTEST_SKIP() << "ffprobe not installed";
  auto p = probe_video((dir / "sbs.mp4").string());
  EXPECT_EQ(p["codec_name"], VideoWriter::h264_available() ? "h264" : "mpeg4");
  EXPECT_EQ(p["pix_fmt"], "yuv420p");
  EXPECT_EQ(p["width"], "320");
  EXPECT_EQ(p["height"], "180");
  EXPECT_EQ(p["nb_read_frames"], std::to_string(kFrames));
}

TEST(VideoCommand, AnchorWalkShowsHistoryThenTheSixSteps) {
  const fs::path dir = out_dir("anchor");
  VideoJob job = small_job(dir / "anchor.gif");
  job.layout = VideoLayout::Triple;
  job.walk = VideoWalk::Anchor;
  job.anchor = 4;
  job.history_steps = 3;
  const views::VideoResult r = views::make_video(job);
  EXPECT_EQ(r.frames, 3 + 1 + 6);  // t = -1.5 s .. +3.0 s
  if (!have_tool("ffprobe")) GTEST_SKIP() << "ffprobe not installed";
  auto p = probe_video((dir / "anchor.gif").string());
  EXPECT_EQ(p["codec_name"], "gif");
  EXPECT_EQ(p["nb_read_frames"], "10");
}

TEST(VideoCommand, AnchorWalkStopsAtTheSceneEnd) {
  const fs::path dir = out_dir("anchor_end");
  VideoJob job = small_job(dir / "end/");
  job.layout = VideoLayout::Single;
  job.walk = VideoWalk::Anchor;
  job.anchor = kFrames - 3;  // only 2 future frames exist in the scene
  EXPECT_EQ(views::make_video(job).frames, 3 + 1 + 2);
}

TEST(VideoCommand, GridOfForecastersToPngFrames) {
  const fs::path dir = out_dir("grid");
  VideoJob job = small_job(dir / "frames/");
  job.forecasts = {world().copy, world().warp};
  job.labels = {"copy last frame", "warp"};
  job.layout = VideoLayout::Grid;
  job.width = 480;
  job.height = 200;
  job.horizon_steps = 3;
  EXPECT_EQ(views::make_video(job).frames, kFrames);
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames")) files += e.is_regular_file();
  EXPECT_EQ(files, size_t(kFrames));
  const ImageRGBA f = read_png(dir / "frames" / "frame_00005.png");
  EXPECT_EQ(f.width, 480);
  EXPECT_EQ(f.height, 200);
}

TEST(VideoCommand, BadInputIsAClearErrorAndLeavesNothing) {
  const fs::path dir = out_dir("bad");
  VideoJob job = small_job(dir / "x.mp4");
  job.scene = "scene-nope";
  std::string err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find("scene-nope"), std::string::npos) << err;
  EXPECT_NE(err.find(world().scene), std::string::npos) << "lists the scenes it has: " << err;

  job = small_job(dir / "x.mp4");
  job.forecasts = {};
  err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find("--forecast"), std::string::npos) << err;

  job = small_job(dir / "x.mp4");
  job.forecasts = {dir / "no_such_forecasts"};
  err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find("no_such_forecasts"), std::string::npos) << err;

  job = small_job(dir / "x.mp4");
  job.horizon_steps = 7;
  err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find("--horizon"), std::string::npos) << err;
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(VideoCommand, ATruncatedForecastMidVideoNamesTheFileAndLeavesNoVideo) {
  const fs::path dir = out_dir("truncated");
  // A private copy of the forecasts with one file cut short.
  const fs::path fc = dir / "fc";
  fs::copy(world().warp, fc, fs::copy_options::recursive);
  const Dataset ds = read_dataset(world().data);
  const Scene& scene = ds.scenes.at(0);
  const fs::path victim = forecast_sample_path(fc, scene.name, scene.frames[6].token);
  fs::resize_file(victim, fs::file_size(victim) / 2);
  VideoJob job = small_job(dir / "cut.mp4");
  job.forecasts = {fc};
  job.horizon_steps = 1;
  const std::string err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find(victim.string()), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "cut.mp4"));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename(), "fc") << "left behind: " << e.path();
}

TEST(VideoCommand, CancelledRunStopsAndRemovesItsOutput) {
  const fs::path dir = out_dir("cancel");
  VideoJob job = small_job(dir / "c.mp4");
  std::atomic<bool> cancel{false};
  job.cancel = &cancel;
  int64_t frames_done = 0;
  job.progress = [&](int64_t done, int64_t) {
    frames_done = done;
    if (done == 3) cancel = true;  // as SIGINT does in the command
  };
  const std::string err = error_of([&] { views::make_video(job); });
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
  EXPECT_LT(frames_done, kFrames);
  EXPECT_TRUE(fs::is_empty(dir)) << "no video and no temporary left";
}
