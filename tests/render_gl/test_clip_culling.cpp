// The CPU culling in front of llvmpipe (render/gl/clip_culling.h): which triangles each pass
// keeps, and that a pass still draws everything that reaches its view.
#include <gtest/gtest.h>

#include <cmath>

#include "exports/png.h"
#include "render/gl/clip_culling.h"
#include "render/renderer.h"
#include "render_gl_fixtures.h"

namespace occ {
namespace {

using gl::ClipBox;
using gl::ClipCuller;
using gl::GlVertex;

GlVertex at(float x, float y, float z) {
  GlVertex v{};
  v.position[0] = x;
  v.position[1] = y;
  v.position[2] = z;
  return v;
}

// Culls the triangles (three vertices each) with the identity as clip_from_world, so positions
// are clip coordinates with w = 1: the box is [-1, 1]^3 unless `box` narrows x and y.
std::vector<uint32_t> kept(const std::vector<GlVertex>& vertices, const ClipBox& box = {}) {
  std::vector<uint32_t> indices(vertices.size());
  for (uint32_t i = 0; i < indices.size(); ++i) indices[i] = i;
  std::vector<uint32_t> out = {99};  // appends after what is there
  const ClipCuller culler(vertices, Eigen::Matrix4f::Identity(), box);
  const uint32_t n = culler.append_visible(indices, 0, uint32_t(indices.size()), out);
  EXPECT_EQ(n + 1, out.size());
  EXPECT_EQ(out.front(), 99u);
  std::vector<uint32_t> triangles;
  for (size_t i = 1; i < out.size(); i += 3) triangles.push_back(out[i] / 3);
  return triangles;
}

TEST(ClipCulling, DropsOnlyTrianglesWhollyBeyondOnePlane) {
  const std::vector<GlVertex> v = {
      at(0, 0, 0), at(0.5f, 0, 0), at(0, 0.5f, 0),           // 0: inside
      at(1.2f, 0, 0), at(1.5f, 0, 0), at(1.2f, 0.5f, 0),     // 1: right of x = 1
      at(0.8f, 0, 0), at(1.5f, 0, 0), at(1.2f, 0.5f, 0),     // 2: across x = 1
      at(-3, -3, 0), at(3, -3, 0), at(0, 3, 0),              // 3: vertices outside different
                                                             //    planes, covers the box
      at(0, 0, 1.5f), at(0.5f, 0, 2), at(0, 0.5f, 3),        // 4: beyond the far plane
      at(0, 0, -1.5f), at(0.5f, 0, -2), at(0, 0.5f, -3),     // 5: before the near plane
      at(0, -1.2f, 0), at(0.5f, -1.1f, 0), at(0, -2, 0),     // 6: below y = -1
      at(1, 0, 0), at(1, 0.5f, 0), at(1, 0.2f, 0.5f),        // 7: on x = 1 (edge-on): kept
  };
  EXPECT_EQ(kept(v), (std::vector<uint32_t>{0, 2, 3, 7}));
}

TEST(ClipCulling, NarrowedBoxIsTheScissorRectangle) {
  ClipBox box;
  box.x0 = -0.25f;
  box.x1 = 0.5f;
  const std::vector<GlVertex> v = {
      at(0.6f, 0, 0), at(0.9f, 0, 0), at(0.7f, 0.5f, 0),     // 0: right of the rectangle
      at(-0.5f, 0, 0), at(-0.3f, 0, 0), at(-0.4f, 0.5f, 0),  // 1: left of it
      at(0.4f, 0, 0), at(0.9f, 0, 0), at(0.7f, 0.5f, 0),     // 2: across its right edge
  };
  EXPECT_EQ(kept(v, box), (std::vector<uint32_t>{2}));
}

TEST(ClipCulling, TrianglesBehindAPerspectiveEyeAreDroppedAndOrderIsKept) {
  Camera camera;
  camera.eye = {0, 0, 10};
  camera.target = {10, 0, 10};
  camera.width = camera.height = 64;
  std::vector<GlVertex> v = {
      at(5, 0, 10), at(5, 1, 10), at(5, 0, 11),        // 0: ahead
      at(-5, 0, 10), at(-5, 1, 10), at(-5, 0, 11),     // 1: behind the eye
      at(-5, -1, 9), at(8, 0, 10), at(-5, 1, 11),      // 2: from behind to ahead: kept
      at(6, -200, 10), at(6, -190, 10), at(6, -195, 11),  // 3: far off to the right
      at(7, 0, 10), at(7, 1, 10), at(7, 0, 11),        // 4: ahead again, after the others
  };
  std::vector<uint32_t> indices(v.size());
  for (uint32_t i = 0; i < indices.size(); ++i) indices[i] = i;
  std::vector<uint32_t> out;
  ClipCuller(v, camera.view_projection()).append_visible(indices, 0, uint32_t(v.size()), out);
  EXPECT_EQ(out, (std::vector<uint32_t>{0, 1, 2, 6, 7, 8, 12, 13, 14}));
}

// A floor and a tower just outside a camera looking straight down at the tower's shadow: the
// camera pass drops the tower, the shadow pass must not.
RenderScene tower_scene(bool with_tower) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  const uint8_t floor = uint8_t(OccClass::DriveableSurface);
  for (int i = 0; i < scene.grid.spec.nx; ++i)
    for (int j = 0; j < scene.grid.spec.ny; ++j) scene.grid.at(i, j, 0) = floor;
  if (with_tower)  // x 0..2 m, y -0.8..1.2 m, 6 m above the floor's top
    for (int i = 100; i < 105; ++i)
      for (int j = 98; j < 103; ++j)
        for (int k = 1; k < 16; ++k) scene.grid.at(i, j, k) = uint8_t(OccClass::Manmade);
  scene.light.sun_azimuth_deg = 180;  // the sun towards -x: the shadow falls along +x
  scene.light.sun_elevation_deg = 30;  // 6 m / tan 30 = 10.4 m long
  scene.outputs.class_id = true;
  return scene;
}

TEST(ClipCulling, CasterOutsideTheViewStillShadowsIt) {
  Camera camera;
  camera.eye = {7, 0.2f, 20};
  camera.target = {7, 0.2f, -0.6f};
  camera.up = {1, 0, 0};
  camera.fov_y_deg = 12;
  camera.width = camera.height = 96;
  std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL);
  const RenderOutput lit = renderer->render(tower_scene(false), camera);
  const RenderOutput shaded = renderer->render(tower_scene(true), camera);
  write_png(test::output_file("culling_tower_shadow.png"), shaded.color);
  for (uint8_t id : shaded.class_id.values)
    ASSERT_EQ(id, uint8_t(OccClass::DriveableSurface)) << "the tower must be out of view";
  // The middle third of the image lies in the shadow (the tower is 2 m wide in y, the view
  // ~4.4 m): darker there with the tower than without.
  double sum_lit = 0, sum_shaded = 0;
  int n = 0;
  for (int y = 32; y < 64; ++y)
    for (int x = 40; x < 56; ++x) {
      const size_t p = 4 * (size_t(y) * 96 + size_t(x));
      for (int c = 0; c < 3; ++c) {
        sum_lit += lit.color.pixels[p + c];
        sum_shaded += shaded.color.pixels[p + c];
      }
      ++n;
    }
  EXPECT_LT(sum_shaded / n, 0.85 * sum_lit / n)  // measured 0.78
      << "lit " << sum_lit / n << ", with the tower " << sum_shaded / n;
}

}  // namespace
}  // namespace occ
