// Golden images of the GL backend (small, in tests/data/render_gl/). A pixel differs when a
// channel is off by more than kTolerance; a test fails when more than kMaxDifferingShare of the
// pixels differ (llvmpipe is deterministic, the slack absorbs LLVM/Mesa version drift).
// OCC_UPDATE_GOLDEN=1 rewrites the references; failures leave <name>_<context>_diff.png to look
// at. Every image is checked on both GL contexts (EGL and OSMesa) against the same reference: the
// context must not change what is drawn. A context that is not built in fails the test.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "exports/png.h"
#include "render/renderer.h"
#include "render_gl_fixtures.h"

namespace occ {
namespace {

namespace fs = std::filesystem;
constexpr int kTolerance = 12;
constexpr double kMaxDifferingShare = 0.01;
constexpr int kWidth = 240, kHeight = 135;

// One renderer per context for the whole run.
Renderer& gl_renderer(GlContextKind context) {
  static std::map<GlContextKind, std::unique_ptr<Renderer>> renderers;
  std::unique_ptr<Renderer>& r = renderers[context];
  if (!r) r = create_renderer(Backend::GL, RendererOptions{context});
  return *r;
}

class GlGolden : public ::testing::TestWithParam<GlContextKind> {
 protected:
  void expect_matches_golden(const RenderScene& scene, const std::string& view,
                             const std::string& name);
};

void GlGolden::expect_matches_golden(const RenderScene& scene, const std::string& view,
                                     const std::string& name) {
  const Camera camera = camera_preset(view, scene.grid.spec, kWidth, kHeight);
  const std::string context(gl_context_name(GetParam()));
  const RenderOutput out = gl_renderer(GetParam()).render(scene, camera);
  const fs::path reference = fs::path(OCC_TEST_DATA_DIR) / "render_gl" / (name + ".png");
  write_png(test::output_file(name + "_" + context + ".png"), out.color);
  const char* update = std::getenv("OCC_UPDATE_GOLDEN");
  // The references come from one context (OSMesa); the other is compared with them.
  if (update != nullptr && std::string(update) == "1" && GetParam() == GlContextKind::OSMesa) {
    write_png(reference, out.color);
    GTEST_SKIP() << "updated " << reference;
  }
  ASSERT_TRUE(fs::exists(reference)) << reference << " is missing (run with OCC_UPDATE_GOLDEN=1)";
  const ImageRGBA golden = read_png(reference);
  const ImageCompare cmp = compare_images(out.color, golden, kTolerance);
  const auto allowed = int64_t(kMaxDifferingShare * kWidth * kHeight);
  if (!cmp.within(allowed))
    write_png(test::output_file(name + "_" + context + "_diff.png"),
              difference_image(out.color, golden, kTolerance));
  EXPECT_TRUE(cmp.within(allowed))
      << name << " on " << context << ": " << cmp.differing_pixels << " pixels differ (max "
      << allowed << "), max channel difference " << cmp.max_channel_difference;
}

TEST_P(GlGolden, RealSampleChase) {
  auto grid = test::load_occ3d_sample();
  ASSERT_TRUE(grid) << "missing " << test::occ3d_sample_path();
  expect_matches_golden(test::scene_with_trajectories(*grid), "chase", "sample_chase");
}

TEST_P(GlGolden, RealSampleOverviewAntialiased) {
  auto grid = test::load_occ3d_sample();
  ASSERT_TRUE(grid) << "missing " << test::occ3d_sample_path();
  RenderScene scene = test::scene_with_trajectories(*grid);
  scene.quality.supersample = 2;  // 4x MSAA and the 4-tap shadow filter
  expect_matches_golden(scene, "overview", "sample_overview_msaa");
}

TEST_P(GlGolden, RealSampleMaskDimmed) {
  auto grid = test::load_occ3d_sample();
  ASSERT_TRUE(grid) << "missing " << test::occ3d_sample_path();
  RenderScene scene;
  scene.grid = *grid;
  scene.mask_mode = MaskMode::Dim;
  scene.palette = Palette::NuScenes;
  expect_matches_golden(scene, "orbit", "sample_orbit_dim_nuscenes");
}

TEST_P(GlGolden, DiffErrorsOnly) {
  auto truth = test::load_occ3d_sample();
  ASSERT_TRUE(truth) << "missing " << test::occ3d_sample_path();
  OccupancyGrid forecast = *truth;
  const GridSpec& s = truth->spec;
  // Drop the upper half of every column and relabel vegetation: FN, and wrong-class voxels.
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        uint8_t& v = forecast.at(i, j, k);
        if (k >= 6 && (i + j) % 3 == 0)
          v = kFree;
        else if (v == 16 && i % 2 == 0)
          v = 15;
        else if (v == kFree && k == 1 && (i * 7 + j) % 97 == 0)
          v = 4;  // false positives
      }
  RenderScene scene = test::scene_with_trajectories(forecast);
  scene.truth = *truth;
  scene.diff_mode = DiffMode::ErrorsOnly;
  expect_matches_golden(scene, "chase", "diff_errors_chase");
}

TEST_P(GlGolden, EmptyGrid) {
  RenderScene scene = test::scene_with_trajectories(OccupancyGrid::empty());
  expect_matches_golden(scene, "chase", "empty_chase");
}

TEST_P(GlGolden, FullGrid) {
  RenderScene scene;
  scene.grid = test::full_grid(15);
  expect_matches_golden(scene, "overview", "full_overview");
}

INSTANTIATE_TEST_SUITE_P(Contexts, GlGolden,
                         ::testing::Values(GlContextKind::Egl, GlContextKind::OSMesa),
                         [](const auto& info) { return std::string(gl_context_name(info.param)); });

}  // namespace
}  // namespace occ
