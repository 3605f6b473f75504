// Golden images: small (160x120) renders of a synthetic street in every view and in both diff
// modes, compared with tests/data/render/golden_*.png. To accept intended changes, run with
// OCC_UPDATE_GOLDEN=1 and look at the new images before committing them.
#include <gtest/gtest.h>

#include <cstdlib>

#include "exports/png.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render_test_util.h"

namespace occ {
namespace {

constexpr int kWidth = 160, kHeight = 120;
constexpr int kTolerance = 3;          // per channel, absorbs float differences across CPUs
constexpr int64_t kMaxDiffering = 96;  // 0.5 % of the pixels

RenderScene street_scene() {
  RenderScene scene;
  scene.grid = test::synthetic_street();
  TrajectoryOverlay gt;
  gt.points = {{3, 0}, {6, 0.1f}, {9, 0.4f}, {12, 0.9f}, {15, 1.6f}, {18, 2.5f}};
  gt.label = "ground truth";
  scene.trajectories.push_back(gt);
  return scene;
}

// A "forecast" of the street with each kind of error: the truck missed (false negatives), a
// phantom car (false positives), part of a building called vegetation (wrong class).
OccupancyGrid street_forecast() {
  OccupancyGrid f = test::synthetic_street();
  for (int i = 130; i < 160; ++i)
    for (int j = 92; j < 98; ++j)
      for (int k = 2; k < 10; ++k) f.at(i, j, k) = kFree;
  for (int i = 140; i < 151; ++i)
    for (int j = 103; j < 108; ++j)
      for (int k = 2; k < 6; ++k) f.at(i, j, k) = 4;
  for (int i = 60; i < 75; ++i)
    for (int j = 125; j < 150; ++j)
      for (int k = 8; k < 14; ++k) f.at(i, j, k) = 16;
  return f;
}

void check_golden(const std::string& name, const RenderScene& scene, const Camera& cam) {
  static auto renderer = create_renderer(Backend::Embree);
  const RenderOutput out = renderer->render(scene, cam);
  const auto ref_path =
      std::filesystem::path(OCC_TEST_DATA_DIR) / "render" / ("golden_" + name + ".png");
  write_png(test::output_dir() / ("golden_" + name + ".png"), out.color);
  const char* update = std::getenv("OCC_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    write_png(ref_path, out.color);
    GTEST_SKIP() << "updated " << ref_path;
  }
  ASSERT_TRUE(std::filesystem::exists(ref_path))
      << ref_path << " is missing; run with OCC_UPDATE_GOLDEN=1 to create it";
  const ImageRGBA ref = read_png(ref_path);
  const ImageCompare cmp = compare_images(out.color, ref, kTolerance);
  if (!cmp.within(kMaxDiffering))
    write_png(test::output_dir() / ("golden_" + name + ".diff.png"),
              difference_image(out.color, ref, kTolerance));
  EXPECT_TRUE(cmp.within(kMaxDiffering))
      << name << ": " << cmp.differing_pixels << " pixels differ (max channel difference "
      << cmp.max_channel_difference << "); see "
      << (test::output_dir() / ("golden_" + name + ".diff.png"));
}

class GoldenView : public ::testing::TestWithParam<std::string> {};

TEST_P(GoldenView, MatchesReference) {
  const RenderScene scene = street_scene();
  check_golden(GetParam(), scene, camera_preset(GetParam(), scene.grid.spec, kWidth, kHeight));
}

INSTANTIATE_TEST_SUITE_P(Presets, GoldenView,
                         ::testing::Values("bev", "chase", "front", "orbit", "overview"));

TEST(Golden, DiffAllMatchesReference) {
  RenderScene scene = street_scene();
  scene.truth = scene.grid;
  scene.grid = street_forecast();
  check_golden("diff_all", scene, camera_preset("overview", scene.grid.spec, kWidth, kHeight));
}

TEST(Golden, DiffErrorsOnlyMatchesReference) {
  RenderScene scene = street_scene();
  scene.truth = scene.grid;
  scene.grid = street_forecast();
  scene.diff_mode = DiffMode::ErrorsOnly;
  PresetOptions po;
  po.yaw_deg = 35;
  po.pitch_deg = 35;
  po.distance = 45;
  check_golden("diff_errors", scene, camera_preset("orbit", scene.grid.spec, kWidth, kHeight, po));
}

TEST(Golden, HighQualityChaseMatchesReference) {
  RenderScene scene = street_scene();
  scene.quality.supersample = 2;
  scene.quality.ambient_occlusion = true;
  check_golden("chase_hq", scene, camera_preset("chase", scene.grid.spec, kWidth, kHeight));
}

}  // namespace
}  // namespace occ
