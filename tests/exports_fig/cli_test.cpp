// The commands as a user runs them: `occ figure`, `occ export-mesh` and `occ plot` on a small
// generated dataset with copy forecasts. The figure PNG is checked for its panel grid (rows x
// columns of rendered panels found on the page's pixels), its SVG for one image per panel.
#include <cstdlib>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <filesystem>

#include <gtest/gtest.h>

#include "exports/png.h"
#include "scenes/atomic_file.h"
#include "tests/exports_fig/test_support.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

const fs::path kOcc = fs::path(OCC_BINARY_DIR) / "bin/occ";

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kOcc)) return;
    // The fixture (two short scenes without masks, copy forecasts) is shared by the test processes
    // ctest starts, and rebuilt when the occ binary changes.
    fixture_ = fs::path(OCC_BINARY_DIR) / "test_outputs/exports_fig/cli_fixture";
    const std::string stamp = std::to_string(fs::last_write_time(kOcc).time_since_epoch().count());
    std::error_code ec;
    fs::create_directories(fixture_.parent_path(), ec);
    // ctest -j runs these tests in parallel processes: one builds the fixture, the others wait.
    int lock = ::open((fixture_.string() + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    ASSERT_GE(lock, 0);
    ::flock(lock, LOCK_EX);
    struct Unlock {
      int fd;
      ~Unlock() { ::close(fd); }
    } unlock{lock};
    if (fs::exists(fixture_ / "stamp") && read_file(fixture_ / "stamp") == stamp) return;
    fs::remove_all(fixture_, ec);
    std::string log;
    int rc = test::run_command(kOcc.string() + " generate -o " + (fixture_ / "ds").string() +
                                   " -n 2 --frames 12 --val-ratio 0.5 --no-lidar-mask --no-camera-mask -q --threads 2",
                               &log);
    ASSERT_EQ(rc, 0) << log;
    rc = test::run_command(kOcc.string() + " forecast --method copy --data " + (fixture_ / "ds").string() + " -o " +
                               (fixture_ / "copy").string() + " -q",
                           &log);
    ASSERT_EQ(rc, 0) << log;
    write_text_atomic(fixture_ / "stamp", stamp);
  }
  void SetUp() override {
    if (!fs::exists(kOcc)) GTEST_SKIP() << "occ not built at " << kOcc;
    // Each test its own output folder: ctest -j runs them at the same time.
    dir_ = test::scratch_dir(std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  static std::string val_scene() {
    for (const auto& e : fs::directory_iterator(fixture_ / "copy"))
      if (e.is_directory()) return e.path().filename().string();
    return "";
  }
  static fs::path dir_, fixture_;
};
fs::path Cli::dir_, Cli::fixture_;

bool is_white(const uint8_t* p) { return p[0] > 250 && p[1] > 250 && p[2] > 250; }

// Runs of non-white pixels longer than min_len along a row (dy = 0) or a column of the image.
int long_runs(const ImageRGBA& img, int x0, int y0, bool horizontal, int min_len) {
  int runs = 0, len = 0;
  int n = horizontal ? img.width : img.height;
  for (int i = 0; i <= n; ++i) {
    bool content = i < n && !is_white(horizontal ? img.at(i, y0) : img.at(x0, i));
    if (content) {
      ++len;
    } else {
      if (len >= min_len) ++runs;
      len = 0;
    }
  }
  return runs;
}

TEST_F(Cli, FigureHasRowsTimesColumnsOfPanels) {
  std::string scene = val_scene();
  ASSERT_FALSE(scene.empty());
  fs::path png = dir_ / "figure.png", svg = dir_ / "figure.svg", pdf = dir_ / "figure.pdf";
  std::string log;
  int rc = test::run_command(kOcc.string() + " figure --data " + (fixture_ / "ds").string() + " --sample " + scene +
                                 "/4 -f " + (fixture_ / "copy").string() +
                                 " --steps 1,2,3 --quality draft --dpi 100 --view bev -q -o " + png.string() +
                                 " -o " + svg.string() + " -o " + pdf.string(),
                             &log);
  ASSERT_EQ(rc, 0) << log;
  ImageRGBA img = read_png(png);
  EXPECT_EQ(img.width, 700);  // 7 in at 100 dpi
  // Find the rows: scan down a column inside the first panel column (right of the row labels).
  int x = img.width * 3 / 10;
  int rows = long_runs(img, x, 0, false, 40);
  EXPECT_EQ(rows, 3) << "ground truth, copy, diff";
  // Find the columns: scan across the middle of the first panel row.
  int y = -1;
  for (int yy = 0, len = 0; yy < img.height; ++yy) {
    len = is_white(img.at(x, yy)) ? 0 : len + 1;
    if (len == 40) {
      y = yy;
      break;
    }
  }
  ASSERT_GT(y, 0);
  EXPECT_EQ(long_runs(img, 0, y, true, 40), 3) << "three time steps";
  test::XmlSummary xml = test::parse_xml(svg);
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_EQ(xml.elements["image"], 9);
  EXPECT_EQ(read_file(pdf).substr(0, 5), "%PDF-");
}

TEST_F(Cli, FigureRejectsBadStepsAndPathsClearly) {
  std::string scene = val_scene();
  std::string log;
  std::string base = kOcc.string() + " figure --data " + (fixture_ / "ds").string() + " --sample " + scene + "/4 -f " +
                     (fixture_ / "copy").string() + " -q";
  EXPECT_EQ(test::run_command(base + " --steps 1,9 -o " + (dir_ / "x.png").string(), &log), 1);
  EXPECT_NE(log.find("--steps: '9' is not a future step 1..6"), std::string::npos) << log;
  EXPECT_EQ(test::run_command(base + " -o " + (dir_ / "x.jpg").string(), &log), 1);
  EXPECT_NE(log.find("x.jpg: unknown figure format"), std::string::npos) << log;
  write_text_atomic(dir_ / "blocker", "x");
  EXPECT_EQ(test::run_command(base + " --steps 1 --quality draft -o " + (dir_ / "blocker/f.png").string(), &log), 1);
  EXPECT_NE(log.find("blocker/f.png"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
}

TEST_F(Cli, ExportMeshOfADatasetFrameCarriesTheTrajectory) {
  std::string scene = val_scene();
  std::string log;
  fs::path glb = dir_ / "frame.glb";
  ASSERT_EQ(test::run_command(kOcc.string() + " export-mesh " + scene + "/1 --data " + (fixture_ / "ds").string() +
                                  " -o " + glb.string(),
                              &log),
            0)
      << log;
  EXPECT_NE(log.find("ego trajectory"), std::string::npos) << log;
  std::string bytes = read_file(glb);
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  EXPECT_NE(bytes.find("\"ego_future\""), std::string::npos);
  EXPECT_NE(bytes.find("\"driveable_surface\""), std::string::npos);
  EXPECT_EQ(test::run_command(kOcc.string() + " export-mesh " + scene + "/99 --data " + (fixture_ / "ds").string() +
                                  " -o " + glb.string(),
                              &log),
            1);
  EXPECT_NE(log.find("out of range"), std::string::npos) << log;
}

// The one frame reference (DATASET:SCENE[:FRAME]) and the older spellings give the same bytes, and
// a bad reference is an error naming it (views/frame_ref.h).
TEST_F(Cli, EveryCommandTakesTheOneFrameReference) {
  const std::string scene = val_scene();
  ASSERT_FALSE(scene.empty());
  const std::string ds = (fixture_ / "ds").string(), copy = (fixture_ / "copy").string();
  const std::string occ = kOcc.string();
  std::string log;
  auto run = [&](const std::string& args) {
    const int rc = test::run_command(occ + " " + args, &log);
    EXPECT_EQ(rc, 0) << args << "\n" << log;
  };
  auto same = [&](const std::string& a, const std::string& b) {
    EXPECT_EQ(read_file(dir_ / a), read_file(dir_ / b)) << a << " vs " << b;
  };
  const std::string fig = " -f " + copy + " --steps 1 --quality draft --dpi 40 --backend gl -q -o ";
  run("figure " + ds + ":" + scene + ":4" + fig + (dir_ / "new.png").string());
  run("figure --data " + ds + " --sample " + scene + "/4" + fig + (dir_ / "old.png").string());
  same("new.png", "old.png");
  const std::string vid = " -f " + copy + " --layout single --size 240x160 -q -o ";
  run("video " + ds + ":" + scene + ":4" + vid + (dir_ / "new.gif").string());
  run("video --data " + ds + " --scene " + scene + " --walk anchor --anchor 4 --forecast " + copy +
      " --layout single --size 240x160 -q -o " + (dir_ / "old.gif").string());
  same("new.gif", "old.gif");
  run("export-mesh " + ds + ":" + scene + ":1 -o " + (dir_ / "new.glb").string());
  run("export-mesh " + scene + "/1 --data " + ds + " -o " + (dir_ / "old.glb").string());
  same("new.glb", "old.glb");

  const std::string bad = ds + ":no-such-scene:1";
  EXPECT_EQ(test::run_command(occ + " render " + bad + " -o " + (dir_ / "x.png").string(), &log), 1);
  EXPECT_NE(log.find(bad + ": dataset " + ds + " has no scene 'no-such-scene' (it has "), std::string::npos) << log;
  EXPECT_EQ(test::run_command(occ + " figure " + ds + ":" + scene + ":99" + fig + (dir_ / "x.png").string(), &log), 1);
  EXPECT_NE(log.find(ds + ":" + scene + ":99: scene '" + scene + "' has 12 frames; index 99 is out of range"),
            std::string::npos)
      << log;
  EXPECT_EQ(test::run_command(occ + " video " + ds + ":" + scene + ":4 --walk rolling" + vid + (dir_ / "x.gif").string(),
                              &log),
            1);
  EXPECT_NE(log.find("a frame in the reference is the anchor of --walk anchor"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
  EXPECT_FALSE(fs::exists(dir_ / "x.gif"));
}

TEST_F(Cli, PlotFromEvalReports) {
  std::string log;
  ASSERT_EQ(test::run_command(kOcc.string() + " eval --data " + (fixture_ / "ds").string() + " -f " +
                                  (fixture_ / "copy").string() + " -o " + (dir_ / "eval").string() + " -q",
                              &log),
            0)
      << log;
  fs::path json = dir_ / "eval/eval-occworld.json";
  ASSERT_TRUE(fs::exists(json)) << log;
  fs::path svg = dir_ / "metrics.svg";
  ASSERT_EQ(test::run_command(kOcc.string() + " plot -e " + json.string() + " -e " + json.string() +
                                  " --label copy --label again -o " + svg.string(),
                              &log),
            0)
      << log;
  test::XmlSummary xml = test::parse_xml(svg);
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_GT(xml.elements["path"], 40);
  write_text_atomic(dir_ / "broken.json", "{\"method\": \"x\"");
  EXPECT_EQ(test::run_command(kOcc.string() + " plot -e " + (dir_ / "broken.json").string() + " -o " +
                                  (dir_ / "b.svg").string(),
                              &log),
            1);
  EXPECT_NE(log.find("broken.json: not valid JSON"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "b.svg"));
}

}  // namespace
}  // namespace occ
