// The GL backend on its own: context, orientation, projection, depth, buffers, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "exports/png.h"
#include "render/renderer.h"
#include "render_gl_fixtures.h"
#include "scenes/error.h"

namespace occ {
namespace {

Renderer& gl_renderer() {
  static std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL);
  return *renderer;
}

std::map<int, int> class_histogram(const Buffer2D<uint8_t>& ids) {
  std::map<int, int> h;
  for (uint8_t v : ids.values) ++h[v];
  return h;
}

TEST(GlBackend, DescribesA45CoreLlvmpipeContext) {
  const std::string d = gl_renderer().description();
  EXPECT_NE(d.find("4.5"), std::string::npos) << d;
  EXPECT_NE(d.find("Core"), std::string::npos) << d;
  EXPECT_EQ(gl_renderer().backend(), Backend::GL);
}

TEST(GlBackend, RendersTheRealSample) {
  auto grid = test::load_occ3d_sample();
  if (!grid) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  RenderScene scene = test::scene_with_trajectories(*grid);
  for (const std::string& view : camera_preset_names()) {
    const Camera camera = camera_preset(view, scene.grid.spec, 480, 270);
    const RenderOutput out = gl_renderer().render(scene, camera);
    ASSERT_EQ(out.color.width, 480);
    ASSERT_EQ(out.class_id.width, 480);
    ASSERT_EQ(out.depth.height, 270);
    write_png(test::output_file("sample_" + view + ".png"), out.color);
    const auto h = class_histogram(out.class_id);
    int voxel_pixels = 0;
    for (const auto& [id, count] : h)
      if (id < kNumSemanticClasses) voxel_pixels += count;
    EXPECT_GT(voxel_pixels, 480 * 270 / 10) << view;
  }
}

}  // namespace
}  // namespace occ
