// Baseline forecasters, so that the whole pipeline (forecast -> eval -> video/figure) runs before
// the world model exists, and so that model numbers have a floor to beat:
//   copy: every future step repeats the last observed frame (FACTS.md section 5's "copy last
//         frame" row);
//   warp: the last observed frame's static world is moved by the ego motion (ground truth =
//         oracle poses, or constant velocity from the last two poses) into each future ego frame;
//         voxels of the agents' boxes stay fixed in the world or move at the boxes' constant
//         velocity.
// Trajectories come from a constant-velocity ego planner for both.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "analysis/forecast_io.h"
#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ {

enum class BaselineMethod { Copy, Warp };
enum class EgoMotionSource { GroundTruth, ConstantVelocity };
enum class AgentMotion { Static, ConstantVelocity };

std::optional<BaselineMethod> parse_baseline_method(std::string_view name);  // copy | warp
std::optional<EgoMotionSource> parse_ego_motion(std::string_view name);      // gt | cv
std::optional<AgentMotion> parse_agent_motion(std::string_view name);        // static | cv

struct BaselineOptions {
  BaselineMethod method = BaselineMethod::Copy;
  EgoMotionSource ego_motion = EgoMotionSource::ConstantVelocity;
  AgentMotion agents = AgentMotion::ConstantVelocity;
  int horizon = kFutureSteps;
  double box_margin = 0.2;  // metres added around agent boxes when picking their voxels
};
// "copy" / "warp (ego motion: constant velocity, agents: constant velocity)"; for manifests.
std::string describe(const BaselineOptions& options);

// The ego's velocity (m/s, ego frame of `frame`) from the last two poses; the frame's ego_speed
// along x when there is no earlier frame.
Eigen::Vector2d ego_velocity(const Scene& scene, int frame);
// Constant-velocity plan: waypoint t at velocity * (t + 1) * 0.5 s, ego frame of `frame`.
Trajectory constant_velocity_plan(const Scene& scene, int frame, int horizon = kFutureSteps);
// Pose of the ego at future step t (0-based) expressed in the ego frame of `frame`
// ("current from future"). GroundTruth needs the future frames (throws past the scene's end).
std::vector<Eigen::Isometry3d> future_ego_poses(const Scene& scene, int frame, int horizon,
                                                EgoMotionSource source);

// Warps `current` (ego frame of the current sample) into the ego frame of a future sample whose
// pose in the current frame is `current_from_future`, `dt` seconds later. Agents (boxes in the
// current ego frame) move by velocity * dt when `agents` is ConstantVelocity.
OccupancyGrid warp_grid(const OccupancyGrid& current, const Eigen::Isometry3d& current_from_future,
                        const std::vector<AgentBox>& agents, double dt, AgentMotion agents_motion,
                        double box_margin = 0.2);

// The forecast of one sample: `last_observed` is the occupancy of scene.frames[frame].
Forecast baseline_forecast(const Scene& scene, int frame, const OccupancyGrid& last_observed,
                           const BaselineOptions& options);

}  // namespace occ
