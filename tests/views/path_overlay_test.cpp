// views/path_overlay.h: one builder for every ego path: invalid waypoints are skipped (not the
// end of the path), the path starts where the ego is, frames change exactly, and the colours are
// the same in every view.
#include <gtest/gtest.h>

#include <cmath>

#include "views/path_overlay.h"

namespace occ::views {
namespace {

Trajectory path(std::vector<bool> valid) {
  Trajectory t;
  for (size_t i = 0; i < valid.size(); ++i)
    t.points.emplace_back(2.0 * double(i + 1), 0.5 * double(i));
  t.valid = std::move(valid);
  return t;
}

TEST(PathOverlay, SkipsInvalidWaypointsInsteadOfStoppingAtThem) {
  const auto o = path_overlay(path({true, false, true, true, false, true}), 0, PathRole::Truth, {});
  ASSERT_TRUE(o);
  ASSERT_EQ(o->points.size(), 4u);
  EXPECT_FLOAT_EQ(o->points[0].x(), 2);
  EXPECT_FLOAT_EQ(o->points[1].x(), 6);   // waypoint 1 skipped
  EXPECT_FLOAT_EQ(o->points[3].x(), 12);  // waypoint 5 kept after the invalid 4
  EXPECT_EQ(o->start, Eigen::Vector2f::Zero());
}

TEST(PathOverlay, StartsAtTheLastValidWaypointBeforeTheFirstShown) {
  const auto o = path_overlay(path({true, false, true, true}), 2, PathRole::Truth, {});
  ASSERT_TRUE(o);
  EXPECT_FLOAT_EQ(o->start.x(), 2);  // waypoint 1 is invalid: the ego was last seen at waypoint 0
  ASSERT_EQ(o->points.size(), 2u);
  EXPECT_FLOAT_EQ(o->points[0].x(), 6);
  const auto from3 = path_overlay(path({true, true, true, true}), 3, PathRole::Truth, {});
  EXPECT_FLOAT_EQ(from3->start.x(), 6);
}

TEST(PathOverlay, NothingLeftIsNoOverlay) {
  EXPECT_FALSE(path_overlay(path({true, false, false}), 1, PathRole::Truth, {}));
  EXPECT_FALSE(path_overlay(path({true, true}), 2, PathRole::Predicted, {}));
  EXPECT_FALSE(path_overlay(Trajectory{}, 0, PathRole::Truth, {}));
  // A trajectory without validity flags counts every waypoint.
  Trajectory t = path({true, true});
  t.valid.clear();
  EXPECT_EQ(path_overlay(t, 0, PathRole::Truth, {})->points.size(), 2u);
}

TEST(PathOverlay, OneColourPerRoleAndTheLookAsked) {
  const auto truth =
      path_overlay(path({true}), 0, PathRole::Truth, {TrajectoryStyle::Dashed, 0.13f});
  const auto predicted = path_overlay(path({true}), 0, PathRole::Predicted, {});
  EXPECT_EQ(truth->color.g, kTruthPathColor.g);
  EXPECT_EQ(truth->color.r, kTruthPathColor.r);
  EXPECT_EQ(predicted->color.r, kPredictedPathColor.r);
  EXPECT_EQ(predicted->color.g, kPredictedPathColor.g);
  EXPECT_EQ(truth->style, TrajectoryStyle::Dashed);
  EXPECT_FLOAT_EQ(truth->radius, 0.13f);
  EXPECT_EQ(predicted->style, TrajectoryStyle::Solid);
}

// Frame 1 of the scene is 10 m further along x and turned 90 degrees left.
Scene two_frame_scene() {
  Scene s;
  s.frames.resize(2);
  s.frames[1].ego_to_global.translate(Eigen::Vector3d(10, 0, 0));
  s.frames[1].ego_to_global.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  s.frames[0].ego_future = path({true, true, true, true, true, true});
  s.frames[1].ego_future = path({true, true, true});
  return s;
}

TEST(PathOverlay, MovesPathsIntoTheShownFrame) {
  const Scene s = two_frame_scene();
  // Waypoint 4 of frame 0 is at (10, 2) in frame 0 = 2 m to the right of frame 1's ego.
  const auto o = truth_path(s, 0, 1, 4, {});
  ASSERT_TRUE(o);
  EXPECT_NEAR(o->start.x(), 1.5, 1e-5) << "waypoint 3: (8, 1.5) -> (1.5, 2)";
  EXPECT_NEAR(o->start.y(), 2, 1e-5);
  EXPECT_NEAR(o->points[0].x(), 2, 1e-5);
  EXPECT_NEAR(o->points[0].y(), 0, 1e-5);
  // The shown frame's own future is not moved at all.
  const auto own = truth_path(s, 1, 1, 0, {});
  EXPECT_EQ(own->points.size(), 3u);
  EXPECT_EQ(own->points[2], Eigen::Vector2f(6.0f, 1.0f));
  const auto predicted = predicted_path(s, s.frames[0].ego_future, 0, 1, 5, {});
  EXPECT_NEAR(predicted->points[0].x(), 2.5, 1e-5);
  EXPECT_NEAR(predicted->points[0].y(), -2, 1e-5);
}

}  // namespace
}  // namespace occ::views
