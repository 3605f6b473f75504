// The Embree backend renders the real Occ3D sample and synthetic scenes in every view; images
// land in build/test-output/render for people to look at.
#include <gtest/gtest.h>

#include <set>

#include "exports/png.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render_test_util.h"

namespace occ {
namespace {

int distinct_classes(const RenderOutput& out) {
  std::set<uint8_t> s(out.class_id.values.begin(), out.class_id.values.end());
  return int(s.size());
}

TEST(RenderViews, RealSampleRendersInEveryView) {
  RenderScene scene;
  scene.grid = read_labels_npz(test::sample_labels());
  auto renderer = create_renderer(Backend::Embree);
  for (const auto& view : camera_preset_names()) {
    const Camera cam = camera_preset(view, scene.grid.spec, 640, 360);
    const RenderOutput out = renderer->render(scene, cam);
    ASSERT_EQ(out.color.width, 640);
    ASSERT_EQ(out.class_id.width, 640);
    EXPECT_GE(distinct_classes(out), 4) << view;
    write_png(test::output_dir() / ("sample_" + view + ".png"), out.color);
  }
}

}  // namespace
}  // namespace occ
