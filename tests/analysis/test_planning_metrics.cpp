// Planning metrics: L2 in both conventions by hand, the ST-P3 footprint, collisions with parked
// cars and pedestrians, the GT-collision exclusion and obstacles moved between ego frames.
#include <cmath>

#include <gtest/gtest.h>

#include "analysis/planning_metrics.h"
#include "scenes/error.h"

namespace occ {
namespace {

Trajectory traj(std::vector<Eigen::Vector2d> pts) {
  Trajectory t;
  t.frame = CoordFrame::Ego;
  t.points = std::move(pts);
  t.valid.assign(t.points.size(), true);
  return t;
}

Trajectory straight(double speed, double y = 0) {
  std::vector<Eigen::Vector2d> p;
  for (int t = 0; t < 6; ++t) p.emplace_back(speed * (t + 1) * 0.5, y);
  return traj(p);
}

SampleObstacles no_obstacles() {
  SampleObstacles o;
  o.steps.assign(6, {BevGrid(), BevGrid()});
  return o;
}

TEST(PlanningMetrics, L2OfEqualTrajectoriesIsZero) {
  PlanningMetrics m;
  m.add(straight(5), straight(5), no_obstacles());
  for (double s : {1.0, 2.0, 3.0}) {
    EXPECT_DOUBLE_EQ(m.l2(s, PlanningConvention::AtTime), 0.0);
    EXPECT_DOUBLE_EQ(m.l2(s, PlanningConvention::AverageUpTo), 0.0);
  }
}

TEST(PlanningMetrics, L2AtTimeAndAverageUpToByHand) {
  // Per-step error e_t = t + 1 metres (t = 0..5), as a 3-4-5 triangle scaled.
  const Trajectory gt = straight(4);
  std::vector<Eigen::Vector2d> p;
  for (int t = 0; t < 6; ++t)
    p.push_back(gt.points[size_t(t)] + Eigen::Vector2d(0.6, 0.8) * (t + 1));
  PlanningMetrics m;
  m.add(traj(p), gt, no_obstacles());
  // UniAD "at t": steps 2, 4, 6.
  EXPECT_NEAR(m.l2(1, PlanningConvention::AtTime), 2.0, 1e-12);
  EXPECT_NEAR(m.l2(2, PlanningConvention::AtTime), 4.0, 1e-12);
  EXPECT_NEAR(m.l2(3, PlanningConvention::AtTime), 6.0, 1e-12);
  // ST-P3 "average up to t": (1+2)/2, (1+..+4)/4, (1+..+6)/6.
  EXPECT_NEAR(m.l2(1, PlanningConvention::AverageUpTo), 1.5, 1e-12);
  EXPECT_NEAR(m.l2(2, PlanningConvention::AverageUpTo), 2.5, 1e-12);
  EXPECT_NEAR(m.l2(3, PlanningConvention::AverageUpTo), 3.5, 1e-12);
  // Two samples average per step.
  m.add(gt, gt, no_obstacles());
  EXPECT_NEAR(m.l2(3, PlanningConvention::AtTime), 3.0, 1e-12);
  EXPECT_EQ(m.samples(5), 2u);
}

TEST(PlanningMetrics, InvalidStepsAreSkipped) {
  Trajectory gt = straight(4);
  gt.valid[5] = false;
  PlanningMetrics m;
  m.add(straight(5), gt, no_obstacles());
  EXPECT_EQ(m.samples(5), 0u);
  EXPECT_TRUE(std::isnan(m.l2_step(5)));
  EXPECT_EQ(m.samples(4), 1u);
}

TEST(Footprint, Stp3RectangleIs8By4Cells) {
  // 4.084 m x 1.85 m shifted 0.5 m forward: x in [-1.542, 2.542] holds the cell centres
  // -1.25 .. 2.25 (8), y in [-0.925, 0.925] holds -0.75 .. 0.75 (4).
  const BevGrid g;
  EXPECT_EQ(g.size(), 200);
  EXPECT_EQ(FootprintRaster(g).cell_count(), 32u);
}

TEST(BevGrid, FillBoxByCellCentres) {
  BevGrid g;
  g.fill_box({0, 0}, 0, 1.0, 1.0);  // centres +-0.25 inside
  EXPECT_EQ(g.occupied_count(), 4u);
  EXPECT_TRUE(g.at(99, 99));
  EXPECT_TRUE(g.at(100, 100));
  g.clear();
  g.fill_box({10.0, 0}, M_PI / 2, 4.0, 2.0);  // rotated: 2 m along x, 4 m along y
  EXPECT_EQ(g.occupied_count(), 4u * 8u);
  g.clear();
  g.fill_box({200, 0}, 0, 4, 2);  // off the grid: nothing, no crash
  EXPECT_EQ(g.occupied_count(), 0u);
}

SampleObstacles parked_car_at(double x, double y, AgentCategory cat = AgentCategory::Car) {
  SampleObstacles o = no_obstacles();
  for (auto& step : o.steps)
    for (int s = 0; s < kNumObstacleSets; ++s)
      if (is_obstacle(cat, ObstacleSet(s))) step[size_t(s)].fill_box({x, y}, 0, 4.4, 1.9);
  return o;
}

TEST(PlanningMetrics, TrajectoryThroughParkedCarCollides) {
  // Car 10 m ahead. The plan drives through it (5 m/s: 10 m at step 4); the truth swerves 6 m left.
  PlanningMetrics m;
  m.add(straight(5), straight(5, 6.0), parked_car_at(10, 0));
  const auto vp = ObstacleSet::VehiclesAndPedestrians;
  EXPECT_DOUBLE_EQ(m.collision_step(0, vp), 0.0);  // at 2.5 m, front bumper at 5.04 < 7.8
  EXPECT_DOUBLE_EQ(m.collision_step(3, vp), 1.0);  // at 10 m: inside
  EXPECT_DOUBLE_EQ(m.collision_step(5, vp), 0.0);  // at 15 m: footprint starts at 13.46 > 12.2
  EXPECT_DOUBLE_EQ(m.collision_step(3, ObstacleSet::VehiclesOnly), 1.0);
  // Second sample without collision halves the rate; "at 2 s" is step 4.
  m.add(straight(5, 6.0), straight(5, 6.0), parked_car_at(10, 0));
  EXPECT_DOUBLE_EQ(m.collision(2, PlanningConvention::AtTime, vp), 0.5);
}

TEST(PlanningMetrics, GroundTruthCollisionIsExcludedButCounted) {
  PlanningMetrics m;
  m.add(straight(5), straight(5), parked_car_at(10, 0));
  const auto vp = ObstacleSet::VehiclesAndPedestrians;
  EXPECT_DOUBLE_EQ(m.collision_step(3, vp), 0.0);
  EXPECT_EQ(m.gt_collisions(3, vp), 1u);
  EXPECT_EQ(m.samples(3), 1u);  // still in the denominator
}

TEST(PlanningMetrics, PedestriansCountOnlyInTheStp3Set) {
  PlanningMetrics m;
  m.add(straight(5), straight(5, 6.0), parked_car_at(10, 0, AgentCategory::Pedestrian));
  EXPECT_DOUBLE_EQ(m.collision_step(3, ObstacleSet::VehiclesAndPedestrians), 1.0);
  EXPECT_DOUBLE_EQ(m.collision_step(3, ObstacleSet::VehiclesOnly), 0.0);
  // Barriers and cones are never obstacles.
  EXPECT_FALSE(is_obstacle(AgentCategory::Barrier, ObstacleSet::VehiclesAndPedestrians));
  EXPECT_TRUE(is_obstacle(AgentCategory::Bicycle, ObstacleSet::VehiclesOnly));
}

TEST(PlanningMetrics, CollisionConventionsByHand) {
  // Collisions at steps 2 and 4 only (0-based 1 and 3), one sample: the car sits where the plan is
  // at those steps, the truth stays clear.
  SampleObstacles o = no_obstacles();
  const Trajectory plan = straight(5);
  for (int t : {1, 3})
    for (auto& g : o.steps[size_t(t)])
      g.fill_box(plan.points[size_t(t)] + Eigen::Vector2d(0.5, 0), 0, 1, 1);
  PlanningMetrics m;
  m.add(plan, straight(5, -8), o);
  const auto vp = ObstacleSet::VehiclesAndPedestrians;
  EXPECT_DOUBLE_EQ(m.collision(1, PlanningConvention::AtTime, vp), 1.0);
  EXPECT_DOUBLE_EQ(m.collision(2, PlanningConvention::AtTime, vp), 1.0);
  EXPECT_DOUBLE_EQ(m.collision(3, PlanningConvention::AtTime, vp), 0.0);
  EXPECT_DOUBLE_EQ(m.collision(1, PlanningConvention::AverageUpTo, vp), 0.5);
  EXPECT_DOUBLE_EQ(m.collision(2, PlanningConvention::AverageUpTo, vp), 0.5);
  EXPECT_DOUBLE_EQ(m.collision(3, PlanningConvention::AverageUpTo, vp), 2.0 / 6.0);
}

TEST(PlanningMetrics, FutureObstaclesAreMovedIntoTheCurrentEgoFrame) {
  // Ego drives +x at 5 m per frame, heading 90 degrees in the world; a car parked 20 m ahead.
  Scene s;
  s.name = "s";
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d car_global(100, 220, 0.8);
  for (int f = 0; f < 8; ++f) {
    Frame fr;
    fr.token = "t" + std::to_string(f);
    fr.ego_to_global.linear() = R;
    fr.ego_to_global.translation() = Eigen::Vector3d(100, 200 + 5.0 * f, 0);
    AgentBox a;
    a.category = AgentCategory::Car;
    a.center_ego = fr.ego_to_global.inverse() * car_global;
    a.yaw_ego = 0;
    a.size = Eigen::Vector3d(4, 2, 1.6);
    fr.agents.push_back(a);
    s.frames.push_back(fr);
  }
  const SampleObstacles o = future_obstacles(s, 0, 6);
  ASSERT_EQ(o.steps.size(), 6u);
  const BevGrid& g = o.steps[5][0];
  // In frame 0's ego frame the car stays at (20, 0): cells 139/140 along x, 99/100 along y.
  EXPECT_TRUE(g.at(140, 100));
  EXPECT_FALSE(g.at(130, 100));
  EXPECT_EQ(g.occupied_count(), 8u * 4u);
  // Past the scene's end nothing is filled.
  const SampleObstacles late = future_obstacles(s, 5, 6);
  EXPECT_EQ(late.steps[4][0].occupied_count(), 0u);
}

TEST(PlanningMetrics, BadInput) {
  PlanningMetrics m;
  Trajectory shorter = straight(5);
  shorter.points.resize(3);
  shorter.valid.resize(3);
  EXPECT_THROW(m.add(shorter, straight(5), no_obstacles(), "s"), Error);
  Trajectory lidar = straight(5);
  lidar.frame = CoordFrame::Lidar;
  EXPECT_THROW(m.add(lidar, straight(5), no_obstacles(), "s"), Error);
  EXPECT_EQ(parse_planning_convention("stp3"), PlanningConvention::AverageUpTo);
  EXPECT_EQ(parse_planning_convention("uniad"), PlanningConvention::AtTime);
}

}  // namespace
}  // namespace occ
