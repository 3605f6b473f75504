// A voxel at a known position lands on exactly the pixels whose centre rays hit its cube, in
// every preset; the BEV path maps pixels to voxel columns exactly; merged faces leave no cracks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/bev.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render_test_util.h"

namespace occ {
namespace {

// Slab test of a ray against an axis-aligned box.
bool ray_hits_box(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& lo,
                  const Eigen::Vector3f& hi) {
  float t0 = 0.0f, t1 = 1e9f;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / d[a];
    float ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

RenderScene lone_voxel_scene(int i, int j, int k, uint8_t cls) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  scene.grid.at(i, j, k) = cls;
  scene.ego.visible = false;
  scene.background.ground_plane = false;
  scene.quality.fast_bev = false;  // the ray tracer itself, for every view
  return scene;
}

TEST(Projection, LoneVoxelLandsOnItsPixelsInEveryPreset) {
  auto renderer = create_renderer(Backend::Embree);
  const int i = 120, j = 101, k = 4;  // 8.2 m ahead, 0.6 m left, z 0.6..1.0 m
  const RenderScene scene = lone_voxel_scene(i, j, k, 4);
  const GridSpec& spec = scene.grid.spec;
  const Eigen::Vector3f lo = spec.origin + spec.voxel_size * Eigen::Vector3f(i, j, k);
  const Eigen::Vector3f hi = lo + Eigen::Vector3f::Constant(spec.voxel_size);
  for (const auto& view : camera_preset_names()) {
    const Camera cam = camera_preset(view, spec, 320, 240);
    const RenderOutput out = renderer->render(scene, cam);
    int expected = 0, agree = 0, rendered = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        Eigen::Vector3f o, d;
        cam.ray(x + 0.5f, y + 0.5f, o, d);
        const bool want = ray_hits_box(o, d, lo, hi);
        const bool got = out.class_id.at(x, y) == 4;
        expected += want;
        rendered += got;
        agree += want == got;
      }
    EXPECT_GT(expected, 0) << view << ": the voxel should be in view";
    // Pixels whose centre ray grazes a cube edge may go either way (float rounding).
    EXPECT_GE(agree, cam.width * cam.height - 2) << view;
    EXPECT_NEAR(rendered, expected, 2) << view;
    // The voxel centre projects inside the rendered footprint.
    const auto c = cam.project(spec.voxel_center(i, j, k));
    ASSERT_TRUE(c) << view;
    EXPECT_EQ(out.class_id.at(int(c->pixel.x()), int(c->pixel.y())), 4) << view;
    // Depth at that pixel lies within the cube's depth range.
    const float depth = out.depth.at(int(c->pixel.x()), int(c->pixel.y()));
    EXPECT_GT(depth, 0.0f);
    EXPECT_LT(std::abs(depth - c->depth), spec.voxel_size) << view;
  }
}

TEST(Projection, BevPixelsMapToVoxelColumnsExactly) {
  const GridSpec spec;
  // One pixel per voxel: row 0 is the far (+x) edge, column 0 the left (+y) edge.
  const Camera cam = camera_preset("bev", spec, spec.ny, spec.nx);
  for (int py = 0; py < spec.nx; py += 7)
    for (int px = 0; px < spec.ny; px += 7) {
      const auto col = bev_pixel_column(cam, spec, px, py);
      ASSERT_TRUE(col);
      EXPECT_EQ(col->x(), spec.nx - 1 - py);
      EXPECT_EQ(col->y(), spec.ny - 1 - px);
    }
  // Pixels outside the grid (a wider image) map to nothing.
  const Camera wide = camera_preset("bev", spec, 400, 200);
  EXPECT_FALSE(bev_pixel_column(wide, spec, 0, 100));
  EXPECT_TRUE(bev_pixel_column(wide, spec, 200, 100));
}

TEST(Projection, BevPathShowsTheTopVoxelOfEachPixelsColumn) {
  RenderScene scene;
  scene.grid = test::synthetic_street();
  scene.ego.visible = false;
  const GridSpec& spec = scene.grid.spec;
  const Camera cam = camera_preset("bev", spec, 1080, 1080);
  auto renderer = create_renderer(Backend::Embree);
  const RenderOutput out = renderer->render(scene, cam);
  for (int y = 0; y < cam.height; y += 3)
    for (int x = 0; x < cam.width; x += 3) {
      const auto col = bev_pixel_column(cam, spec, x, y);
      ASSERT_TRUE(col);
      int top = kFree;
      for (int k = spec.nz - 1; k >= 0; --k)
        if (scene.grid.occupied(col->x(), col->y(), k)) {
          top = scene.grid.at(col->x(), col->y(), k);
          break;
        }
      ASSERT_EQ(out.class_id.at(x, y), top) << "pixel " << x << "," << y;
    }
}

// The ray tracer, looking straight down through the merged mesh, sees what the exact BEV path
// sees: rays that slipped through cracks between merged faces would show lower voxels or the
// ground instead.
TEST(Projection, RayTracedTopViewAgreesWithBevPathNoCracks) {
  RenderScene scene;
  scene.grid = read_labels_npz(test::sample_labels());
  scene.ego.visible = false;
  const Camera cam = camera_preset("bev", scene.grid.spec, 1000, 1000);
  auto renderer = create_renderer(Backend::Embree);
  const RenderOutput bev = renderer->render(scene, cam);
  scene.quality.fast_bev = false;
  const RenderOutput traced = renderer->render(scene, cam);
  size_t differ = 0;
  for (size_t p = 0; p < bev.class_id.values.size(); ++p)
    differ += bev.class_id.values[p] != traced.class_id.values[p];
  EXPECT_LE(differ, bev.class_id.values.size() / 2000) << differ << " pixels differ";
}

}  // namespace
}  // namespace occ
