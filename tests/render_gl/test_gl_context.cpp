// GL contexts chosen at run time (--gl): each kind gives a 4.5 core context that says what it is,
// Auto prefers EGL, and both contexts draw the same pixels.
#include <gtest/gtest.h>

#include "render/gl/gl_context.h"
#include "render/renderer.h"
#include "render_gl_fixtures.h"
#include "scenes/error.h"

namespace occ {
namespace {

TEST(GlContext, ParsesTheGlOption) {
  EXPECT_EQ(parse_gl_context("auto"), GlContextKind::Auto);
  EXPECT_EQ(parse_gl_context("egl"), GlContextKind::Egl);
  EXPECT_EQ(parse_gl_context("osmesa"), GlContextKind::OSMesa);
  EXPECT_FALSE(parse_gl_context("glx"));
  EXPECT_FALSE(parse_gl_context("EGL"));
  for (GlContextKind k : {GlContextKind::Auto, GlContextKind::Egl, GlContextKind::OSMesa})
    EXPECT_EQ(parse_gl_context(gl_context_name(k)), k);
}

TEST(GlContext, EglGivesASurfacelessCoreContext) {
  const auto context = gl::create_gl_context(GlContextKind::Egl);
  EXPECT_EQ(context->kind(), GlContextKind::Egl);
  const std::string d = context->description();
  EXPECT_EQ(d.rfind("EGL ", 0), 0u) << d;
  EXPECT_NE(d.find("4.5 (Core Profile)"), std::string::npos) << d;
  EXPECT_NE(context->proc_address("glCreateFramebuffers"), nullptr);
}

TEST(GlContext, OsmesaGivesACoreContext) {
  const auto context = gl::create_gl_context(GlContextKind::OSMesa);
  EXPECT_EQ(context->kind(), GlContextKind::OSMesa);
  const std::string d = context->description();
  EXPECT_EQ(d.rfind("OSMesa: ", 0), 0u) << d;
  EXPECT_NE(d.find("4.5 (Core Profile)"), std::string::npos) << d;
}

TEST(GlContext, AutoPrefersEgl) {
  const auto context = gl::create_gl_context(GlContextKind::Auto);
  EXPECT_EQ(context->kind(), GlContextKind::Egl) << context->description();
  const auto renderer = create_renderer(Backend::GL);
  EXPECT_NE(renderer->description().find("gl: EGL "), std::string::npos) << renderer->description();
}

TEST(GlContext, RenderersOnBothContextsLiveSideBySide) {
  auto egl = create_renderer(Backend::GL, RendererOptions{GlContextKind::Egl});
  auto osmesa = create_renderer(Backend::GL, RendererOptions{GlContextKind::OSMesa});
  RenderScene scene = test::scene_with_trajectories(test::single_voxel_grid(110, 100, 3, 4));
  scene.quality.supersample = 2;
  for (const char* view : {"chase", "orbit", "bev"}) {
    const Camera camera = camera_preset(view, scene.grid.spec, 200, 120);
    const RenderOutput a = egl->render(scene, camera);
    const RenderOutput b = osmesa->render(scene, camera);
    // llvmpipe behind both: the same rasteriser, so the same bytes.
    EXPECT_EQ(a.color.pixels, b.color.pixels) << view;
    EXPECT_EQ(a.class_id.values, b.class_id.values) << view;
    EXPECT_EQ(a.depth.values, b.depth.values) << view;
  }
}

}  // namespace
}  // namespace occ
