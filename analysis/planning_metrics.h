// Open-loop planning metrics as ST-P3 defined them and UniAD, VAD, OccWorld and OccLLaMA report
// them (FACTS.md section 4): L2 between predicted and ground-truth cumulative ego waypoints, and
// the collision rate of the ego footprint with ground-truth agent boxes on a 0.5 m BEV grid.
// All geometry is in the ego frame of the current (last observed) sample: x forward, y left.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scenes/scene.h"

namespace occ {

// How per-step values become the 1 s / 2 s / 3 s columns.
//   AtTime (UniAD; OccWorld's and OccLLaMA's tables): the value at step 2, 4, 6.
//   AverageUpTo (ST-P3, VAD): the mean of the per-step values over steps 1..2k.
enum class PlanningConvention { AtTime, AverageUpTo };
std::string_view planning_convention_name(PlanningConvention c);  // "uniad" / "stp3"
std::optional<PlanningConvention> parse_planning_convention(std::string_view name);
std::string planning_convention_description(PlanningConvention c);

// Which ground-truth boxes are obstacles.
enum class ObstacleSet { VehiclesAndPedestrians, VehiclesOnly };
constexpr int kNumObstacleSets = 2;
std::string_view obstacle_set_name(ObstacleSet s);  // "vehicles+pedestrians" / "vehicles"
bool is_obstacle(AgentCategory c, ObstacleSet s);

// The ST-P3 ego footprint: a rectangle, translated to each waypoint and never rotated.
struct EgoFootprint {
  double length = 4.084;       // along x, metres
  double width = 1.85;         // along y
  double forward_shift = 0.5;  // the rectangle's centre is this far ahead of the waypoint
};

// A square BEV grid of cells centred on the ego: cell (r, c) covers x in
// [-half_extent + r * cell, ...) and y likewise. Default: 200 x 200 cells of 0.5 m over +-50 m.
class BevGrid {
 public:
  explicit BevGrid(double cell = 0.5, double half_extent = 50.0);
  int size() const { return n_; }
  double cell() const { return cell_; }
  double half_extent() const { return half_; }
  bool at(int r, int c) const { return cells_[size_t(r) * size_t(n_) + size_t(c)] != 0; }
  size_t occupied_count() const;
  // Marks the cells whose centres lie inside the oriented rectangle (length along its heading).
  void fill_box(const Eigen::Vector2d& center, double yaw, double length, double width);
  void clear();

 private:
  double cell_, half_;
  int n_;
  std::vector<uint8_t> cells_;
};

// The footprint's cells relative to the grid, ST-P3 style: the cells whose centres lie inside the
// rectangle placed at the ego origin, then shifted per waypoint by floor(waypoint / cell) cells
// and clipped to the grid.
class FootprintRaster {
 public:
  FootprintRaster(const BevGrid& grid, const EgoFootprint& footprint = {});
  bool collides(const BevGrid& obstacles, const Eigen::Vector2d& waypoint) const;
  size_t cell_count() const { return cells_.size(); }

 private:
  int n_;
  double cell_;
  std::vector<std::array<int, 2>> cells_;  // (r, c) at the origin
};

// Obstacles of one sample: per future step t (0-based, at (t + 1) * 0.5 s) and obstacle set, the
// ground-truth boxes of future frame `frame + t + 1` moved into the ego frame of `frame`.
// Steps past the end of the scene stay empty.
struct SampleObstacles {
  std::vector<std::array<BevGrid, kNumObstacleSets>> steps;
};
SampleObstacles future_obstacles(const Scene& scene, int frame, int horizon,
                                 const BevGrid& prototype = BevGrid());

// Accumulates L2 and collisions over an evaluation set.
class PlanningMetrics {
 public:
  explicit PlanningMetrics(int horizon = kFutureSteps, const EgoFootprint& footprint = {});

  int horizon() const { return int(l2_sum_.size()); }
  // One sample: steps where gt.valid is false are skipped. Throws occ::Error(where) when the
  // trajectories are shorter than the horizon or not in the ego frame.
  void add(const Trajectory& pred, const Trajectory& gt, const SampleObstacles& obstacles,
           const std::string& where = "");
  void merge(const PlanningMetrics& other);

  // Per-step values (0-based step). L2 in metres; collision rates as fractions in [0, 1].
  double l2_step(int step) const;
  double collision_step(int step, ObstacleSet set) const;
  uint64_t samples(int step) const { return count_[size_t(step)]; }
  // GT trajectories that themselves collide (excluded from the numerator).
  uint64_t gt_collisions(int step, ObstacleSet set) const {
    return gt_coll_[size_t(step)][size_t(set)];
  }

  // The column for horizon `seconds` (1, 2, 3) under a convention.
  double l2(double seconds, PlanningConvention conv) const;
  double collision(double seconds, PlanningConvention conv, ObstacleSet set) const;

 private:
  double reduce(const std::vector<double>& per_step, double seconds, PlanningConvention conv) const;

  BevGrid grid_;
  FootprintRaster footprint_;
  std::vector<double> l2_sum_;
  std::vector<uint64_t> count_;
  std::vector<std::array<uint64_t, kNumObstacleSets>> coll_;
  std::vector<std::array<uint64_t, kNumObstacleSets>> gt_coll_;
};

}  // namespace occ
