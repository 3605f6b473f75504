#include "analysis/planning_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "scenes/error.h"

namespace occ {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Steps (1-based count) that make up the column for `seconds`.
int steps_for_seconds(double seconds) {
  return int(std::lround(seconds / kStepSeconds));
}

double yaw_of(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.rotation();
  return std::atan2(R(1, 0), R(0, 0));
}

}  // namespace

std::string_view planning_convention_name(PlanningConvention c) {
  return c == PlanningConvention::AtTime ? "uniad" : "stp3";
}

std::optional<PlanningConvention> parse_planning_convention(std::string_view name) {
  if (name == "uniad" || name == "at") return PlanningConvention::AtTime;
  if (name == "stp3" || name == "vad" || name == "avg") return PlanningConvention::AverageUpTo;
  return std::nullopt;
}

std::string planning_convention_description(PlanningConvention c) {
  if (c == PlanningConvention::AtTime)
    return "UniAD convention: L2 and collision at t (steps 2, 4, 6), as OccWorld and OccLLaMA "
           "report";
  return "ST-P3/VAD convention: L2 and collision averaged over the steps up to t";
}

std::string_view obstacle_set_name(ObstacleSet s) {
  return s == ObstacleSet::VehiclesAndPedestrians ? "vehicles+pedestrians" : "vehicles";
}

bool is_obstacle(AgentCategory c, ObstacleSet s) {
  if (is_vehicle(c)) return true;
  return s == ObstacleSet::VehiclesAndPedestrians && c == AgentCategory::Pedestrian;
}

// BevGrid ---------------------------------------------------------------------------------------

BevGrid::BevGrid(double cell, double half_extent)
    : cell_(cell), half_(half_extent), n_(int(std::lround(2 * half_extent / cell))) {
  if (!(cell > 0) || n_ <= 0) throw Error("BevGrid", "cell size and extent must be positive");
  cells_.assign(size_t(n_) * size_t(n_), 0);
}

size_t BevGrid::occupied_count() const {
  return size_t(std::count_if(cells_.begin(), cells_.end(), [](uint8_t v) { return v != 0; }));
}

void BevGrid::clear() {
  std::fill(cells_.begin(), cells_.end(), uint8_t(0));
}

void BevGrid::fill_box(const Eigen::Vector2d& center, double yaw, double length, double width) {
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw));  // heading
  const Eigen::Vector2d ay(-ax.y(), ax.x());
  const double hl = 0.5 * length, hw = 0.5 * width;
  // Step: the box's axis-aligned bound in cells, then the exact centre-inside test.
  const double ex = std::abs(ax.x()) * hl + std::abs(ay.x()) * hw;
  const double ey = std::abs(ax.y()) * hl + std::abs(ay.y()) * hw;
  auto to_cell = [&](double v) { return (v + half_) / cell_ - 0.5; };  // cell whose centre is v
  const int r0 = std::max(0, int(std::ceil(to_cell(center.x() - ex))));
  const int r1 = std::min(n_ - 1, int(std::floor(to_cell(center.x() + ex))));
  const int c0 = std::max(0, int(std::ceil(to_cell(center.y() - ey))));
  const int c1 = std::min(n_ - 1, int(std::floor(to_cell(center.y() + ey))));
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      const Eigen::Vector2d p(-half_ + (r + 0.5) * cell_ - center.x(),
                              -half_ + (c + 0.5) * cell_ - center.y());
      if (std::abs(p.dot(ax)) <= hl && std::abs(p.dot(ay)) <= hw)
        cells_[size_t(r) * size_t(n_) + size_t(c)] = 1;
    }
  }
}

// FootprintRaster -------------------------------------------------------------------------------

FootprintRaster::FootprintRaster(const BevGrid& grid, const EgoFootprint& fp)
    : n_(grid.size()), cell_(grid.cell()) {
  const double x0 = -0.5 * fp.length + fp.forward_shift, x1 = 0.5 * fp.length + fp.forward_shift;
  const double y0 = -0.5 * fp.width, y1 = 0.5 * fp.width;
  for (int r = 0; r < n_; ++r) {
    const double x = -grid.half_extent() + (r + 0.5) * cell_;
    if (x < x0 || x > x1) continue;
    for (int c = 0; c < n_; ++c) {
      const double y = -grid.half_extent() + (c + 0.5) * cell_;
      if (y >= y0 && y <= y1) cells_.push_back({r, c});
    }
  }
}

bool FootprintRaster::collides(const BevGrid& obstacles, const Eigen::Vector2d& w) const {
  const int dr = int(std::floor(w.x() / cell_)), dc = int(std::floor(w.y() / cell_));
  for (const auto& rc : cells_) {
    const int r = std::clamp(rc[0] + dr, 0, n_ - 1), c = std::clamp(rc[1] + dc, 0, n_ - 1);
    if (obstacles.at(r, c)) return true;
  }
  return false;
}

// Obstacles -------------------------------------------------------------------------------------

SampleObstacles future_obstacles(const Scene& scene, int frame, int horizon,
                                 const BevGrid& prototype) {
  SampleObstacles out;
  out.steps.assign(size_t(horizon), {prototype, prototype});
  for (auto& s : out.steps)
    for (auto& g : s) g.clear();
  if (frame < 0 || frame >= int(scene.frames.size())) return out;
  const Eigen::Isometry3d global_to_cur = scene.frames[size_t(frame)].ego_to_global.inverse();
  for (int t = 0; t < horizon; ++t) {
    const int f = frame + t + 1;
    if (f >= int(scene.frames.size())) break;
    const Frame& fut = scene.frames[size_t(f)];
    const Eigen::Isometry3d cur_from_fut = global_to_cur * fut.ego_to_global;
    const double dyaw = yaw_of(cur_from_fut);
    for (const AgentBox& a : fut.agents) {
      const Eigen::Vector3d c = cur_from_fut * a.center_ego;
      for (int s = 0; s < kNumObstacleSets; ++s) {
        if (!is_obstacle(a.category, ObstacleSet(s))) continue;
        out.steps[size_t(t)][size_t(s)].fill_box(c.head<2>(), a.yaw_ego + dyaw, a.size.x(),
                                                 a.size.y());
      }
    }
  }
  return out;
}

// PlanningMetrics -------------------------------------------------------------------------------

PlanningMetrics::PlanningMetrics(int horizon, const EgoFootprint& footprint)
    : grid_(), footprint_(grid_, footprint) {
  if (horizon <= 0) throw Error("PlanningMetrics", "horizon must be positive");
  l2_sum_.assign(size_t(horizon), 0.0);
  count_.assign(size_t(horizon), 0);
  coll_.assign(size_t(horizon), {0, 0});
  gt_coll_.assign(size_t(horizon), {0, 0});
}

void PlanningMetrics::add(const Trajectory& pred, const Trajectory& gt,
                          const SampleObstacles& obstacles, const std::string& where) {
  const size_t h = size_t(horizon());
  if (pred.points.size() < h)
    throw Error(where, "predicted trajectory has " + std::to_string(pred.points.size()) +
                           " waypoints, expected " + std::to_string(h));
  if (gt.points.size() < h)
    throw Error(where, "ground-truth trajectory has " + std::to_string(gt.points.size()) +
                           " waypoints, expected " + std::to_string(h));
  if (pred.frame != CoordFrame::Ego || gt.frame != CoordFrame::Ego)
    throw Error(where, "planning metrics need trajectories in the ego frame");
  for (size_t t = 0; t < h; ++t) {
    if (t < gt.valid.size() && !gt.valid[t]) continue;
    if (!pred.points[t].allFinite()) throw Error(where, "predicted waypoint is not finite");
    l2_sum_[t] += (pred.points[t] - gt.points[t]).norm();
    count_[t]++;
    if (t >= obstacles.steps.size()) continue;
    for (int s = 0; s < kNumObstacleSets; ++s) {
      const BevGrid& obs = obstacles.steps[t][size_t(s)];
      // A step where the ground truth itself collides (box noise, the ego's own box) counts as
      // no collision but stays in the denominator.
      if (footprint_.collides(obs, gt.points[t])) {
        gt_coll_[t][size_t(s)]++;
        continue;
      }
      if (footprint_.collides(obs, pred.points[t])) coll_[t][size_t(s)]++;
    }
  }
}

void PlanningMetrics::merge(const PlanningMetrics& o) {
  if (o.horizon() != horizon()) throw Error("PlanningMetrics", "cannot merge different horizons");
  for (size_t t = 0; t < l2_sum_.size(); ++t) {
    l2_sum_[t] += o.l2_sum_[t];
    count_[t] += o.count_[t];
    for (size_t s = 0; s < size_t(kNumObstacleSets); ++s) {
      coll_[t][s] += o.coll_[t][s];
      gt_coll_[t][s] += o.gt_coll_[t][s];
    }
  }
}

double PlanningMetrics::l2_step(int step) const {
  const uint64_t n = count_.at(size_t(step));
  return n ? l2_sum_[size_t(step)] / double(n) : kNaN;
}

double PlanningMetrics::collision_step(int step, ObstacleSet set) const {
  const uint64_t n = count_.at(size_t(step));
  return n ? double(coll_[size_t(step)][size_t(set)]) / double(n) : kNaN;
}

double PlanningMetrics::reduce(const std::vector<double>& per_step, double seconds,
                               PlanningConvention conv) const {
  const int k = steps_for_seconds(seconds);
  if (k < 1 || k > horizon()) return kNaN;
  if (conv == PlanningConvention::AtTime) return per_step[size_t(k - 1)];
  double sum = 0;
  for (int t = 0; t < k; ++t) sum += per_step[size_t(t)];
  return sum / k;
}

double PlanningMetrics::l2(double seconds, PlanningConvention conv) const {
  std::vector<double> v(static_cast<size_t>(horizon()));
  for (int t = 0; t < horizon(); ++t) v[size_t(t)] = l2_step(t);
  return reduce(v, seconds, conv);
}

double PlanningMetrics::collision(double seconds, PlanningConvention conv, ObstacleSet set) const {
  std::vector<double> v(static_cast<size_t>(horizon()));
  for (int t = 0; t < horizon(); ++t) v[size_t(t)] = collision_step(t, set);
  return reduce(v, seconds, conv);
}

}  // namespace occ
