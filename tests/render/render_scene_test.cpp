// Scenes the renderer must handle: empty and full grids, diff classification and styles, mask
// modes, vehicle models (and unreadable ones), trajectories, bad scene parameters.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "exports/png.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "render_test_util.h"

namespace occ {
namespace {

std::set<uint8_t> classes_in(const RenderOutput& out) {
  return {out.class_id.values.begin(), out.class_id.values.end()};
}

class RenderSceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = create_renderer(Backend::Embree).release(); }
  static void TearDownTestSuite() { delete renderer_; }
  static Renderer* renderer_;
};
Renderer* RenderSceneTest::renderer_ = nullptr;

TEST_F(RenderSceneTest, EmptyGridShowsSkyGroundAndEgo) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  const Camera cam = camera_preset("chase", scene.grid.spec, 160, 90);
  const RenderOutput out = renderer_->render(scene, cam);
  const auto seen = classes_in(out);
  EXPECT_EQ(seen, (std::set<uint8_t>{kPixelGround, kPixelEgo, kPixelBackground}));
  // Sky above, ground below.
  EXPECT_EQ(out.class_id.at(80, 0), kPixelBackground);
  EXPECT_EQ(out.class_id.at(5, 89), kPixelGround);
  EXPECT_TRUE(std::isinf(out.depth.at(80, 0)));
  EXPECT_GT(out.depth.at(5, 89), 0.0f);
}

TEST_F(RenderSceneTest, FullGridRendersAsOneBlock) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  std::fill(scene.grid.semantics.begin(), scene.grid.semantics.end(), uint8_t(15));
  for (const auto& view : camera_preset_names()) {
    const Camera cam = camera_preset(view, scene.grid.spec, 96, 64);
    const RenderOutput out = renderer_->render(scene, cam);
    EXPECT_TRUE(classes_in(out).count(15)) << view;
  }
  const auto geom = build_scene_geometry(scene);
  EXPECT_EQ(geom.voxels.triangle_count(), 10u);  // 5 sides of one box (no bottom)
}

TEST_F(RenderSceneTest, DiffLabelsClassifyEveryCase) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  scene.truth = OccupancyGrid::empty();
  scene.grid.at(1, 1, 1) = 4, scene.truth->at(1, 1, 1) = 4;   // correct
  scene.grid.at(2, 1, 1) = 4, scene.truth->at(2, 1, 1) = 10;  // wrong class
  scene.grid.at(3, 1, 1) = 4;                                 // false positive
  scene.truth->at(4, 1, 1) = 7;                               // false negative
  const GridSpec& s = scene.grid.spec;
  auto labels = display_labels(scene);
  EXPECT_EQ(labels[s.index(1, 1, 1)], 4);
  EXPECT_EQ(labels[s.index(2, 1, 1)], kPixelWrongClass);
  EXPECT_EQ(labels[s.index(3, 1, 1)], kPixelFalsePositive);
  EXPECT_EQ(labels[s.index(4, 1, 1)], kPixelFalseNegative);
  EXPECT_EQ(labels[s.index(5, 1, 1)], kLabelEmpty);
  scene.diff_mode = DiffMode::ErrorsOnly;
  labels = display_labels(scene);
  EXPECT_EQ(labels[s.index(1, 1, 1)], kLabelEmpty);
  EXPECT_EQ(labels[s.index(2, 1, 1)], kPixelWrongClass);
  // The three error styles differ from each other and from every class colour.
  const MaterialTable m = make_materials(scene);
  std::set<std::tuple<int, int, int>> colours;
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    const Rgb rgb = class_color(c, scene.palette);
    colours.insert({rgb.r, rgb.g, rgb.b});
  }
  for (uint8_t d : {kPixelWrongClass, kPixelFalsePositive, kPixelFalseNegative}) {
    const Rgb rgb = diff_color(d);
    EXPECT_TRUE(colours.insert({rgb.r, rgb.g, rgb.b}).second) << int(d);
    EXPECT_EQ(m[d].pixel_class, d);
  }
  EXPECT_EQ(m[kPixelFalseNegative].pattern, SurfacePattern::Stripes);
  EXPECT_EQ(m[kPixelFalsePositive].pattern, SurfacePattern::Plain);
}

TEST_F(RenderSceneTest, DiffOfTheSampleAgainstItselfHasNoErrors) {
  RenderScene scene;
  scene.grid = read_labels_npz(test::sample_labels());
  scene.truth = scene.grid;
  scene.diff_mode = DiffMode::ErrorsOnly;
  const auto labels = display_labels(scene);
  EXPECT_TRUE(
      std::all_of(labels.begin(), labels.end(), [](uint8_t l) { return l == kLabelEmpty; }));
}

TEST_F(RenderSceneTest, MaskModesHideOrDimVoxelsOutsideTheCameraMask) {
  RenderScene scene;
  scene.grid = read_labels_npz(test::sample_labels());
  ASSERT_TRUE(scene.grid.has_camera_mask());
  size_t occupied = 0, visible = 0;
  for (size_t v = 0; v < scene.grid.spec.count(); ++v) {
    occupied += scene.grid.semantics[v] != kFree;
    visible += scene.grid.semantics[v] != kFree && scene.grid.mask_camera[v];
  }
  ASSERT_LT(visible, occupied);
  auto count = [](const std::vector<uint8_t>& l, auto pred) {
    return size_t(std::count_if(l.begin(), l.end(), pred));
  };
  scene.mask_mode = MaskMode::Hide;
  EXPECT_EQ(count(display_labels(scene), [](uint8_t l) { return l != kLabelEmpty; }), visible);
  scene.mask_mode = MaskMode::Dim;
  const auto dim = display_labels(scene);
  EXPECT_EQ(count(dim, [](uint8_t l) { return l != kLabelEmpty; }), occupied);
  EXPECT_EQ(count(dim, [](uint8_t l) { return l != kLabelEmpty && (l & kLabelDimmed); }),
            occupied - visible);
  const RenderOutput out =
      renderer_->render(scene, camera_preset("overview", scene.grid.spec, 160, 120));
  EXPECT_GE(classes_in(out).size(), 5u);  // dimmed voxels keep their class id
}

TEST_F(RenderSceneTest, TrajectoriesAreDrawnAsTubes) {
  RenderScene scene;
  scene.grid = test::synthetic_street();
  TrajectoryOverlay t;
  t.points = {{3, 0}, {6, 0.2f}, {9, 0.6f}, {12, 1.2f}, {15, 2}, {18, 3}};
  scene.trajectories.push_back(t);
  t.style = TrajectoryStyle::Dashed;
  t.points = {{3, -1}, {6, -1}, {9, -1.2f}, {12, -1.5f}, {15, -2}, {18, -2.5f}};
  scene.trajectories.push_back(t);
  const auto geom = build_scene_geometry(scene);
  EXPECT_EQ(geom.trajectories[0].segments.size(), 6u);
  EXPECT_GT(geom.trajectories[1].segments.size(), 6u);  // dashes
  EXPECT_EQ(geom.trajectories[1].markers.size(), 6u);
  for (const auto& view : {"chase", "bev"}) {
    const RenderOutput out =
        renderer_->render(scene, camera_preset(view, scene.grid.spec, 320, 180));
    EXPECT_TRUE(classes_in(out).count(kPixelTrajectory)) << view;
    write_png(test::output_dir() / (std::string("trajectories_") + view + ".png"), out.color);
  }
}

TEST_F(RenderSceneTest, VehicleModelsLoadAndUnreadableOnesAreRejected) {
  const auto dir = test::output_dir();
  RenderScene scene;
  scene.grid = test::synthetic_street();
  // A missing file, a file that is not a model, an empty model.
  scene.ego.model_path = (dir / "no_such_car.obj").string();
  try {
    renderer_->render(scene, camera_preset("chase", scene.grid.spec, 64, 36));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_car.obj"), std::string::npos) << e.what();
  }
  const auto garbage = dir / "garbage_car.glb";
  std::ofstream(garbage) << "this is not a model";
  scene.ego.model_path = garbage.string();
  EXPECT_THROW(renderer_->render(scene, camera_preset("chase", scene.grid.spec, 64, 36)), Error);
  // A readable OBJ: a tetrahedron, scaled to the ego size and drawn.
  const auto obj = dir / "tetra_car.obj";
  std::ofstream(obj)
      << "v 0 0 0\nv 4 0 0\nv 0 2 0\nv 0 0 1.5\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  scene.ego.model_path = obj.string();
  const auto geom = build_scene_geometry(scene);
  EXPECT_EQ(geom.ego.triangle_count(), 4u);
  const RenderOutput out =
      renderer_->render(scene, camera_preset("chase", scene.grid.spec, 160, 90));
  EXPECT_TRUE(classes_in(out).count(kPixelEgo));
}

TEST_F(RenderSceneTest, BadSceneParametersAreRejected) {
  RenderScene scene;
  scene.grid = OccupancyGrid::empty();
  const Camera cam = camera_preset("chase", scene.grid.spec, 32, 32);
  scene.quality.supersample = 0;
  EXPECT_THROW(renderer_->render(scene, cam), Error);
  scene.quality.supersample = 1;
  scene.light.sun_elevation_deg = 120;
  EXPECT_THROW(renderer_->render(scene, cam), Error);
  scene.light = {};
  GridSpec other;
  other.nz = 8;
  scene.truth = OccupancyGrid::empty(other);
  EXPECT_THROW(renderer_->render(scene, cam), Error);
  scene.truth.reset();
  scene.grid.semantics[0] = 40;  // label out of range
  EXPECT_THROW(renderer_->render(scene, cam), Error);
  scene.grid = OccupancyGrid::empty();
  Camera bad = cam;
  bad.fov_y_deg = -5;
  EXPECT_THROW(renderer_->render(scene, bad), Error);
}

TEST_F(RenderSceneTest, SupersamplingAndAoChangeTheImageButNotTheBuffers) {
  RenderScene scene;
  scene.grid = test::synthetic_street();
  const Camera cam = camera_preset("chase", scene.grid.spec, 160, 90);
  const RenderOutput base = renderer_->render(scene, cam);
  scene.quality.supersample = 2;
  scene.quality.ambient_occlusion = true;
  const RenderOutput hq = renderer_->render(scene, cam);
  EXPECT_GT(compare_images(base.color, hq.color, 3).differing_pixels, 100);
  size_t same = 0;
  for (size_t p = 0; p < base.class_id.values.size(); ++p)
    same += base.class_id.values[p] == hq.class_id.values[p];
  EXPECT_EQ(same, base.class_id.values.size());  // both sample the pixel centres
}

}  // namespace
}  // namespace occ
