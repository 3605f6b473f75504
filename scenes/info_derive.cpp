// Speeds and statuses an info file leaves out (info_derive.h).
#include "scenes/info_derive.h"

#include <algorithm>
#include <unordered_map>

namespace occ::info_json {

void derive_ego_speeds(Scene& scene, const std::vector<bool>& derive) {
  const size_t n = scene.frames.size();
  for (size_t k = 0; k < n; ++k) {
    if (!derive[k]) continue;
    Frame& f = scene.frames[k];
    if (n >= 2) {
      // Frames are strictly time-ordered (checked by the reader), so dt > 0. On a curve the
      // chord underestimates the arc by 1 - sin(h/2) / (h/2) for a heading change h over the
      // difference: under 1 % while the ego turns less than 28 degrees in that time (1 s).
      const Frame& a = scene.frames[k == 0 ? 0 : k - 1];
      const Frame& b = scene.frames[std::min(k + 1, n - 1)];
      const double dt = b.timestamp - a.timestamp;
      f.ego_speed = (b.ego_to_global.translation() - a.ego_to_global.translation()).norm() / dt;
      f.ego_speed_source = EgoSpeedSource::Poses;
    } else if (!f.ego_future.points.empty() && f.ego_future.valid[0]) {
      f.ego_speed = f.ego_future.points[0].norm() / kStepSeconds;
      f.ego_speed_source = EgoSpeedSource::EgoFuture;
    } else {
      f.ego_speed = 0;
      f.ego_speed_source = EgoSpeedSource::Unknown;
    }
  }
}

namespace {

AgentStatus status_rule(AgentCategory category, double speed, bool track_moves) {
  const bool moving = speed > kMovingSpeed;
  switch (category) {
    case AgentCategory::Pedestrian:
      // Sitting or lying down cannot be told from a velocity.
      return moving ? AgentStatus::Moving : AgentStatus::Standing;
    case AgentCategory::Bicycle:
    case AgentCategory::Motorcycle:
      // A moving cycle has a rider; a still one has one when its track moves elsewhere in the
      // scene (waiting at a light), else it is taken as parked without one.
      return moving || track_moves ? AgentStatus::WithRider : AgentStatus::WithoutRider;
    case AgentCategory::Bus:
      // mmdet3d's rule: a bus standing still is stopped (at a stop), not parked.
      return moving ? AgentStatus::Moving : AgentStatus::Stopped;
    case AgentCategory::Car:
    case AgentCategory::Truck:
    case AgentCategory::Trailer:
    case AgentCategory::ConstructionVehicle:
      if (moving) return AgentStatus::Moving;
      return track_moves ? AgentStatus::Stopped : AgentStatus::Parked;
    case AgentCategory::TrafficCone:
    case AgentCategory::Barrier:
      break;
  }
  return AgentStatus::None;
}

bool has_statuses(AgentCategory c) {
  return c != AgentCategory::TrafficCone && c != AgentCategory::Barrier;
}

}  // namespace

void derive_statuses(Scene& scene, const std::vector<bool>& derive) {
  // Fastest known speed of each track over the scene.
  std::unordered_map<int, double> track_speed;
  for (size_t k = 0; k < scene.frames.size(); ++k) {
    if (!derive[k]) continue;
    for (const AgentBox& a : scene.frames[k].agents)
      if (a.track_id >= 0 && a.velocity_known) {
        double& s = track_speed[a.track_id];
        s = std::max(s, a.velocity_ego.norm());
      }
  }
  for (size_t k = 0; k < scene.frames.size(); ++k) {
    if (!derive[k]) continue;
    for (AgentBox& a : scene.frames[k].agents) {
      if (!has_statuses(a.category) || !a.velocity_known) continue;
      auto it = a.track_id >= 0 ? track_speed.find(a.track_id) : track_speed.end();
      const bool track_moves = it != track_speed.end() && it->second > kTrackMovesSpeed;
      a.status = status_rule(a.category, a.velocity_ego.norm(), track_moves);
      a.status_derived = true;
    }
  }
}

}  // namespace occ::info_json
