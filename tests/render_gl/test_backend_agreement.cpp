// Both backends draw the same camera identically: the same voxel lands on the same pixel. Their
// class-id buffers (what each pixel centre sees) must agree on >= 99% of pixels in every preset.
#include <gtest/gtest.h>

#include <cstdio>

#include "exports/png.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "render_gl_fixtures.h"
#include "scenes/error.h"
#include "scenes/generator.h"

namespace occ {
namespace {

constexpr double kMinAgreement = 0.99;

double agreement(const Buffer2D<uint8_t>& a, const Buffer2D<uint8_t>& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.values.size() != b.values.size() || a.values.empty()) return 0.0;
  size_t same = 0;
  for (size_t n = 0; n < a.values.size(); ++n) same += a.values[n] == b.values[n];
  return double(same) / double(a.values.size());
}

// Where the buffers disagree (red) over the GL image, for a person to look at.
ImageRGBA disagreement_image(const RenderOutput& gl, const RenderOutput& embree) {
  ImageRGBA image = gl.color;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      uint8_t* p = image.at(x, y);
      if (gl.class_id.at(x, y) != embree.class_id.at(x, y)) {
        p[0] = 255, p[1] = 0, p[2] = 0;
      } else {
        for (int c = 0; c < 3; ++c) p[c] = uint8_t(128 + p[c] / 2);
      }
    }
  return image;
}

void expect_backends_agree(const RenderScene& scene, const std::string& name, int width, int height,
                           const std::vector<std::string>& views = camera_preset_names()) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "Embree backend not built";
  static std::unique_ptr<Renderer> gl = create_renderer(Backend::GL);
  static std::unique_ptr<Renderer> embree = create_renderer(Backend::Embree);
  for (const std::string& view : views) {
    const Camera camera = camera_preset(view, scene.grid.spec, width, height);
    const RenderOutput a = gl->render(scene, camera);
    const RenderOutput b = embree->render(scene, camera);
    const double agree = agreement(a.class_id, b.class_id);
    std::printf("  %-10s %-9s class-id agreement %.4f\n", name.c_str(), view.c_str(), agree);
    EXPECT_GE(agree, kMinAgreement) << name << " / " << view;
    if (agree < 0.999)
      write_png(test::output_file("agreement_" + name + "_" + view + ".png"),
                disagreement_image(a, b));
  }
}

RenderScene fast_scene(OccupancyGrid grid) {
  RenderScene scene = test::scene_with_trajectories(std::move(grid));
  scene.light.shadows = false;  // class ids do not depend on light
  scene.outputs.depth = false;
  return scene;
}

TEST(BackendAgreement, RealSampleEveryPreset) {
  auto grid = test::load_occ3d_sample();
  if (!grid) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  expect_backends_agree(fast_scene(*grid), "sample", 320, 180);
}

TEST(BackendAgreement, GeneratedFrameEveryPreset) {
  GeneratorOptions options;
  options.scenes = 1;
  options.frames = 2;
  options.lidar_mask = false;
  options.camera_mask = false;
  expect_backends_agree(fast_scene(generate_scene(options, 0).grids[1]), "generated", 320, 180);
}

TEST(BackendAgreement, DiffViewEveryPreset) {
  auto truth = test::load_occ3d_sample();
  if (!truth) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  // A "forecast": the truth shifted by two voxels along x, so every diff category appears.
  OccupancyGrid forecast = OccupancyGrid::empty(truth->spec);
  const GridSpec& s = truth->spec;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k)
        forecast.at(i, j, k) = truth->at(std::min(s.nx - 1, i + 2), j, k);
  RenderScene scene = fast_scene(forecast);
  scene.truth = *truth;
  expect_backends_agree(scene, "diff", 320, 180);
}

// Top-down views normally take the exact per-column path in both backends; here GL rasterises
// and Embree ray traces the same mesh. Pixel centres within llvmpipe's 1/256-pixel snapping of
// a voxel edge may land on either side, so this runs at a size where a voxel spans pixels.
TEST(BackendAgreement, RasterisedBevMatchesRayTracedBev) {
  auto grid = test::load_occ3d_sample();
  if (!grid) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  RenderScene scene = fast_scene(*grid);
  scene.quality.fast_bev = false;
  expect_backends_agree(scene, "sample_raster", 600, 600, {"bev"});
}

// prepare_scene() + render(prepared) is render(scene) split in two (occ video prepares the next
// frame while this one draws): the same pixels in both backends, also when a scene prepared
// for a top-down camera (no mesh: the BEV path reads labels) is drawn with another camera.
TEST(PreparedScene, DrawsTheSamePixelsAsRenderingTheScene) {
  auto grid = test::load_occ3d_sample();
  if (!grid) GTEST_SKIP() << "no " << test::occ3d_sample_path();
  const RenderScene scene = test::scene_with_trajectories(*grid);
  const Camera chase = camera_preset("chase", scene.grid.spec, 240, 135);
  const Camera bev = camera_preset("bev", scene.grid.spec, 200, 200);
  const auto for_chase = prepare_scene(scene, chase);
  const auto for_bev = prepare_scene(scene, bev);
  EXPECT_TRUE(for_chase->voxel_mesh);
  EXPECT_FALSE(for_bev->voxel_mesh);
  EXPECT_GT(for_chase->geometry.voxels.indices.size(), 0u);
  for (Backend backend : {Backend::GL, Backend::Embree}) {
    if (!backend_available(backend)) continue;
    std::unique_ptr<Renderer> renderer = create_renderer(backend);
    const std::string name(backend_name(backend));
    const RenderOutput direct = renderer->render(scene, chase);
    const RenderOutput prepared = renderer->render(*for_chase, chase);
    const RenderOutput lazily_meshed = renderer->render(*for_bev, chase);
    EXPECT_EQ(prepared.color.pixels, direct.color.pixels) << name;
    EXPECT_EQ(prepared.class_id.values, direct.class_id.values) << name;
    EXPECT_EQ(lazily_meshed.color.pixels, direct.color.pixels) << name;
    EXPECT_EQ(renderer->render(*for_bev, bev).color.pixels,
              renderer->render(scene, bev).color.pixels)
        << name;
  }
  RenderScene bad = scene;
  bad.grid.semantics.pop_back();
  EXPECT_THROW(prepare_scene(bad, chase), Error);
}

}  // namespace
}  // namespace occ
