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

TEST(GlBackend, ImageIsTopRowFirstWithSkyAboveGround) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  scene.ego.visible = false;
  const Camera camera = camera_preset("front", scene.grid.spec, 160, 90);
  const RenderOutput out = gl_renderer().render(scene, camera);
  for (int x = 0; x < 160; ++x) {
    EXPECT_EQ(out.class_id.at(x, 0), kPixelBackground) << x;
    EXPECT_EQ(out.class_id.at(x, 89), kPixelGround) << x;
  }
  // Sky is blue (b > r), the ground grey; the colour buffer has the same orientation.
  EXPECT_GT(out.color.at(80, 0)[2], out.color.at(80, 0)[0]);
  EXPECT_NEAR(out.color.at(80, 89)[0], out.color.at(80, 89)[2], 25);
  EXPECT_TRUE(std::isinf(out.depth.at(80, 0)));
  EXPECT_GT(out.depth.at(80, 89), 0.0f);
}

TEST(GlBackend, LeftOfTheEgoIsLeftInTheImage) {
  // A tall column 6 m ahead and 4 m to the left (+y) of the ego.
  const GridSpec spec;
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  scene.ego.visible = false;
  const auto column = spec.locate(Eigen::Vector3f(6.0f, 4.0f, 0.0f));
  ASSERT_TRUE(column);
  for (int k = 0; k < spec.nz; ++k) scene.grid.at(column->x(), column->y(), k) = 15;
  const RenderOutput out = gl_renderer().render(scene, camera_preset("front", spec, 320, 180));
  int left = 0, right = 0;
  for (int y = 0; y < 180; ++y)
    for (int x = 0; x < 320; ++x)
      if (out.class_id.at(x, y) == 15) (x < 160 ? left : right)++;
  EXPECT_GT(left, 20);
  EXPECT_EQ(right, 0);
}

TEST(GlBackend, SingleVoxelLandsOnItsProjectedPixelsAtItsDepth) {
  const GridSpec spec;
  RenderScene scene;
  scene.ego.visible = false;
  scene.background.ground_plane = false;
  const int i = 125, j = 110, k = 4;  // 10 m ahead, 4 m left, 0.8 m above the grid's bottom
  scene.grid = test::single_voxel_grid(i, j, k, 4);
  for (const std::string& view : camera_preset_names()) {
    const Camera camera = camera_preset(view, spec, 320, 180);
    RenderScene s = scene;
    s.quality.fast_bev = false;  // rasterise the top-down view too
    const RenderOutput out = gl_renderer().render(s, camera);
    // The voxel's centre projects onto a pixel showing the voxel at about the depth of its
    // front face (within half a voxel diagonal of the centre's depth).
    const auto projected = camera.project(spec.voxel_center(i, j, k));
    ASSERT_TRUE(projected) << view;
    const int px = int(projected->pixel.x()), py = int(projected->pixel.y());
    ASSERT_TRUE(px >= 0 && py >= 0 && px < 320 && py < 180) << view;
    EXPECT_EQ(out.class_id.at(px, py), 4) << view << " at " << px << "," << py;
    EXPECT_NEAR(out.depth.at(px, py), projected->depth, 0.36f) << view;
    int voxel_pixels = 0;
    for (uint8_t v : out.class_id.values) voxel_pixels += v == 4;
    for (size_t n = 0; n < out.class_id.values.size(); ++n)
      EXPECT_TRUE(out.class_id.values[n] == 4 || out.class_id.values[n] == kPixelBackground);
    EXPECT_GE(voxel_pixels, 1) << view;
  }
}

TEST(GlBackend, EmptyGridShowsGroundSkyAndEgo) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  const RenderOutput out =
      gl_renderer().render(scene, camera_preset("chase", scene.grid.spec, 320, 180));
  const auto h = class_histogram(out.class_id);
  for (const auto& [id, count] : h)
    EXPECT_TRUE(id == kPixelGround || id == kPixelBackground || id == kPixelEgo) << id;
  EXPECT_GT(h.count(kPixelEgo) ? h.at(kPixelEgo) : 0, 100);
  write_png(test::output_file("empty_chase.png"), out.color);
}

TEST(GlBackend, FullGridIsOneBlock) {
  RenderScene scene;
  scene.grid = test::full_grid(15);
  scene.ego.visible = false;
  const RenderOutput out =
      gl_renderer().render(scene, camera_preset("overview", scene.grid.spec, 320, 180));
  const auto h = class_histogram(out.class_id);
  EXPECT_GT(h.count(15) ? h.at(15) : 0, 320 * 180 / 4);
  for (const auto& [id, count] : h)  // the block, the floor around it and the sky
    EXPECT_TRUE(id == 15 || id == kPixelGround || id == kPixelBackground) << id;
  write_png(test::output_file("full_overview.png"), out.color);
}

TEST(GlBackend, TransparentBackgroundHasZeroAlphaOnlyWhereNothingIs) {
  RenderScene scene;
  scene.grid = test::single_voxel_grid(110, 100, 3, 4);
  scene.background.kind = BackgroundKind::Transparent;
  scene.background.ground_plane = false;
  for (int supersample : {1, 2}) {
    scene.quality.supersample = supersample;
    const RenderOutput out =
        gl_renderer().render(scene, camera_preset("chase", scene.grid.spec, 160, 90));
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 160; ++x) {
        const uint8_t id = out.class_id.at(x, y), alpha = out.color.at(x, y)[3];
        if (id == kPixelBackground)
          EXPECT_LT(alpha, 255) << x << "," << y;
        else
          EXPECT_GT(alpha, 0) << x << "," << y;
      }
  }
}

TEST(GlBackend, SkipsBuffersTheCallerDoesNotWant) {
  RenderScene scene;
  scene.grid = test::single_voxel_grid(110, 100, 3, 4);
  scene.outputs.class_id = false;
  scene.outputs.depth = false;
  const RenderOutput out =
      gl_renderer().render(scene, camera_preset("chase", scene.grid.spec, 64, 36));
  EXPECT_EQ(out.color.width, 64);
  EXPECT_TRUE(out.class_id.values.empty());
  EXPECT_TRUE(out.depth.values.empty());
}

TEST(GlBackend, RejectsBadCamerasAndScenes) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  Camera camera = camera_preset("chase", scene.grid.spec, 64, 36);
  camera.width = 0;
  EXPECT_THROW(gl_renderer().render(scene, camera), Error);
  camera = camera_preset("chase", scene.grid.spec, 64, 36);
  camera.fov_y_deg = 190.0f;
  EXPECT_THROW(gl_renderer().render(scene, camera), Error);
  camera = camera_preset("chase", scene.grid.spec, 64, 36);
  GridSpec other;
  other.nz = 8;
  scene.truth = OccupancyGrid::empty(other);
  EXPECT_THROW(gl_renderer().render(scene, camera), Error);
  // The renderer still works after rejecting input.
  scene.truth.reset();
  EXPECT_EQ(gl_renderer().render(scene, camera).color.width, 64);
}

TEST(GlBackend, TwoRenderersInOneProcessKeepTheirOwnObjects) {
  RenderScene scene;
  scene.grid = test::single_voxel_grid(110, 100, 3, 4);
  const Camera camera = camera_preset("chase", scene.grid.spec, 96, 54);
  const RenderOutput before = gl_renderer().render(scene, camera);
  {
    auto second = create_renderer(Backend::GL);
    const RenderOutput other = second->render(scene, camera);
    EXPECT_EQ(other.color.pixels, before.color.pixels);
  }  // destroyed while the shared renderer lives on
  const RenderOutput after = gl_renderer().render(scene, camera);
  EXPECT_EQ(after.color.pixels, before.color.pixels);
  EXPECT_EQ(after.class_id.values, before.class_id.values);
}

TEST(GlBackend, RendersManySizesWithOneContext) {
  RenderScene scene;
  scene.grid = test::single_voxel_grid(110, 100, 3, 4);
  for (auto [w, h] : {std::pair{64, 36}, {333, 77}, {17, 200}, {64, 36}}) {
    const RenderOutput out =
        gl_renderer().render(scene, camera_preset("chase", scene.grid.spec, w, h));
    EXPECT_EQ(out.color.width, w);
    EXPECT_EQ(out.class_id.height, h);
  }
}

// From the second frame with the same camera and sun the renderer keeps the sky and fills it in
// after the read-back instead of running the sky pass: the frames must look the same as ones
// drawn with the pass (a fresh renderer's first frame), for a changed grid too, and a changed
// camera or sun must not reuse the old sky.
TEST(GlBackend, KeptSkyLooksLikeTheSkyPass) {
  auto grid = test::load_occ3d_sample();
  if (!grid) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  RenderScene scene = test::scene_with_trajectories(*grid);
  scene.outputs.class_id = false;
  scene.outputs.depth = false;
  RenderScene moved = scene;  // another frame: the grid shifted by 3 voxels
  moved.grid = OccupancyGrid::empty(grid->spec);
  const GridSpec& s = grid->spec;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) moved.grid.at(i, j, k) = grid->at((i + 3) % s.nx, j, k);
  RenderScene low_sun = scene;
  low_sun.light.sun_elevation_deg = 12.0f;  // ahead, in view: its glow moves the sky
  low_sun.light.sun_azimuth_deg = 10.0f;

  auto first_frame = [](const RenderScene& sc, const Camera& cam) {
    return create_renderer(Backend::GL)->render(sc, cam).color;
  };
  auto expect_alike = [](const ImageRGBA& a, const ImageRGBA& b, const std::string& what) {
    ASSERT_EQ(a.pixels.size(), b.pixels.size()) << what;
    size_t differ = 0;
    int worst = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
      const int d = std::abs(int(a.pixels[i]) - int(b.pixels[i]));
      differ += d > 0;
      worst = std::max(worst, d);
    }
    EXPECT_LE(worst, 2) << what;
    EXPECT_LT(differ, a.pixels.size() / 100) << what;
  };
  std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL);
  const Camera chase = camera_preset("chase", s, 320, 180);
  const Camera front = camera_preset("front", s, 320, 180);
  const ImageRGBA reference = first_frame(scene, chase);
  renderer->render(scene, chase);  // first frame: sky pass; the second keeps the sky
  for (int frame = 0; frame < 2; ++frame)
    expect_alike(renderer->render(scene, chase).color, reference, "same frame again");
  expect_alike(renderer->render(moved, chase).color, first_frame(moved, chase), "next frame");
  for (int frame = 0; frame < 2; ++frame)  // the second keeps the front camera's sky
    expect_alike(renderer->render(scene, front).color, first_frame(scene, front), "new camera");
  expect_alike(renderer->render(low_sun, front).color, first_frame(low_sun, front), "new sun");
  // Most of the frame is sky when the grid is empty.
  RenderScene empty = low_sun;
  empty.grid = OccupancyGrid::empty(s);
  for (int frame = 0; frame < 2; ++frame)
    expect_alike(renderer->render(empty, front).color, first_frame(empty, front), "empty grid");
}

}  // namespace
}  // namespace occ
