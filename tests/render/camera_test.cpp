// Cameras: validation of bad parameters, matrices that agree with project()/ray(), presets.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

#include "render/camera.h"
#include "scenes/error.h"

namespace occ {
namespace {

void expect_camera_error(const Camera& cam, const std::string& fragment) {
  try {
    cam.validate();
    FAIL() << "expected occ::Error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(e.where(), "camera");
  }
}

TEST(Camera, RejectsBadParameters) {
  Camera ok;
  EXPECT_NO_THROW(ok.validate());
  Camera c = ok;
  c.fov_y_deg = 0;
  expect_camera_error(c, "field of view");
  c = ok;
  c.fov_y_deg = 180;
  expect_camera_error(c, "field of view");
  c = ok;
  c.eye.x() = std::numeric_limits<float>::quiet_NaN();
  expect_camera_error(c, "eye is not finite");
  c = ok;
  c.target = c.eye;
  expect_camera_error(c, "coincide");
  c = ok;
  c.up = (c.target - c.eye) * 3.0f;
  expect_camera_error(c, "parallel");
  c = ok;
  c.width = 0;
  expect_camera_error(c, "image size");
  c = ok;
  c.height = 20000;
  expect_camera_error(c, "image size");
  c = ok;
  c.projection = ProjectionKind::Orthographic;
  c.ortho_height = -1;
  expect_camera_error(c, "orthographic height");
  c = ok;
  c.near_clip = 0;
  expect_camera_error(c, "near clip");
  c = ok;
  c.far_clip = c.near_clip;
  expect_camera_error(c, "far clip");
}

TEST(Camera, PresetsRejectUnknownNamesAndBadOptions) {
  const GridSpec spec;
  EXPECT_THROW(camera_preset("sideways", spec, 64, 64), Error);
  try {
    camera_preset("sideways", spec, 64, 64);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known: bev, chase"), std::string::npos) << e.what();
  }
  EXPECT_THROW(camera_preset("chase", spec, 0, 64), Error);
  PresetOptions po;
  po.pitch_deg = 90;
  EXPECT_THROW(camera_preset("orbit", spec, 64, 64, po), Error);
  po = {};
  po.fov_y_deg = 200;
  EXPECT_THROW(camera_preset("chase", spec, 64, 64, po), Error);
  EXPECT_THROW(custom_camera({0, 0, 0}, {0, 0, 0}, {0, 0, 1}, 50, 64, 64), Error);
}

// ray() and project() are inverses, and the OpenGL matrices agree with project().
TEST(Camera, RayProjectAndMatricesAgreeInEveryPreset) {
  const GridSpec spec;
  for (const auto& name : camera_preset_names()) {
    const Camera cam = camera_preset(name, spec, 320, 200);
    const Eigen::Matrix4f vp = cam.view_projection();
    for (float px : {0.5f, 100.25f, 319.5f})
      for (float py : {0.5f, 77.0f, 199.5f}) {
        Eigen::Vector3f o, d;
        cam.ray(px, py, o, d);
        EXPECT_NEAR(d.norm(), 1.0f, 1e-5f);
        const Eigen::Vector3f p = o + 15.0f * d;
        const auto pr = cam.project(p);
        ASSERT_TRUE(pr) << name;
        EXPECT_NEAR(pr->pixel.x(), px, 2e-3f) << name;
        EXPECT_NEAR(pr->pixel.y(), py, 2e-3f) << name;
        const Eigen::Vector4f clip = vp * p.homogeneous();
        const Eigen::Vector2f ndc = clip.head<2>() / clip.w();
        EXPECT_NEAR((ndc.x() + 1) * 0.5f * cam.width, px, 2e-2f) << name;
        EXPECT_NEAR((1 - ndc.y()) * 0.5f * cam.height, py, 2e-2f) << name;
        const float z_ndc = clip.z() / clip.w();
        EXPECT_GT(z_ndc, -1.0f);
        EXPECT_LT(z_ndc, 1.0f);
      }
  }
}

TEST(Camera, BevLooksStraightDownWithForwardUp) {
  const GridSpec spec;
  const Camera cam = camera_preset("bev", spec, 400, 400);
  EXPECT_TRUE(is_top_down(cam));
  // A point ahead of the ego (+x) is above the image centre; one to the left (+y) is left of it.
  const auto ahead = cam.project({10, 0, 0}), left = cam.project({0, 10, 0});
  ASSERT_TRUE(ahead && left);
  EXPECT_LT(ahead->pixel.y(), 200.0f);
  EXPECT_NEAR(ahead->pixel.x(), 200.0f, 1e-3f);
  EXPECT_LT(left->pixel.x(), 200.0f);
  EXPECT_NEAR(left->pixel.y(), 200.0f, 1e-3f);
  // The whole grid spans the image exactly: 80 m over 400 px.
  const auto corner = cam.project({40, 40, 0});
  ASSERT_TRUE(corner);
  EXPECT_NEAR(corner->pixel.x(), 0.0f, 1e-3f);
  EXPECT_NEAR(corner->pixel.y(), 0.0f, 1e-3f);
  EXPECT_FALSE(is_top_down(camera_preset("chase", spec, 400, 400)));
}

TEST(Camera, ChaseAndOrbitFollowTheEgo) {
  const GridSpec spec;
  const Camera chase = camera_preset("chase", spec, 320, 180);
  EXPECT_LT(chase.eye.x(), 0.0f);  // behind
  EXPECT_GT(chase.eye.z(), 2.0f);  // above
  const auto ego = chase.project({0, 0, 0});
  ASSERT_TRUE(ego);
  EXPECT_NEAR(ego->pixel.x(), 160.0f, 1e-2f);  // centred left-right
  PresetOptions po;
  po.yaw_deg = 90;
  po.pitch_deg = 20;
  po.distance = 30;
  const Camera orbit = camera_preset("orbit", spec, 320, 180, po);
  EXPECT_NEAR(orbit.eye.y(), 30 * std::cos(20 * 3.14159265f / 180), 1e-3f);  // from the left
  EXPECT_NEAR((orbit.eye - orbit.target).norm(), 30.0f, 1e-3f);
}

}  // namespace
}  // namespace occ

namespace occ {
namespace {

// The overview preset keeps every corner of the grid in the frame at common aspect ratios.
TEST(Camera, OverviewFramesTheWholeGrid) {
  const GridSpec spec;
  for (auto [w, h] : {std::pair{1920, 1080}, std::pair{160, 120}, std::pair{1000, 1000}}) {
    const Camera cam = camera_preset("overview", spec, w, h);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f lo = spec.origin, hi = spec.max_corner();
      const Eigen::Vector3f p(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(),
                              c & 4 ? hi.z() : lo.z());
      const auto pr = cam.project(p);
      ASSERT_TRUE(pr);
      EXPECT_GE(pr->pixel.x(), 0.0f) << w << "x" << h << " corner " << c;
      EXPECT_LE(pr->pixel.x(), float(w)) << w << "x" << h << " corner " << c;
      EXPECT_GE(pr->pixel.y(), 0.0f) << w << "x" << h << " corner " << c;
      EXPECT_LE(pr->pixel.y(), float(h)) << w << "x" << h << " corner " << c;
    }
  }
}

}  // namespace
}  // namespace occ
