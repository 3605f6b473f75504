// Agents and their behaviour: vehicles following lanes with IDM speed control, curve speed
// limits and actuated traffic signals; pedestrians walking on sidewalks and crossing at
// crosswalks during the walk phase; parked cars at the kerb; road works and construction sites;
// the ego vehicle on a planned route. Simulated at 10 Hz, sampled at the 2 Hz keyframes.
// Agents never overlap: every move is checked against the others' boxes before it is taken.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "scenes/gen/road_network.h"
#include "scenes/gen/static_world.h"
#include "scenes/scene.h"

namespace occ::gen {

// One agent at one keyframe, global frame.
struct AgentSample {
  Vec2 pos = Vec2::Zero();  // box centre
  double yaw = 0;
  double speed = 0;         // m/s along the heading
  Vec2 velocity = Vec2::Zero();
  AgentStatus status = AgentStatus::None;
};

struct AgentTrack {
  int track_id = -1;
  AgentCategory category = AgentCategory::Car;
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  // length, width, height
  std::vector<AgentSample> samples;                // one per keyframe
};

struct TrafficOptions {
  double vehicle_density = 1.0;     // scales moving vehicles per lane metre
  double pedestrian_density = 1.0;  // scales pedestrians per sidewalk metre
  double parked_density = 1.0;
  double warmup_seconds = 3.0;
  double dt = 0.1;  // simulation step, seconds
};

struct TrafficResult {
  AgentTrack ego;                  // the ego vehicle (category car)
  std::vector<AgentTrack> agents;  // everything else, including static objects
  Region visited;                  // bounding box of the ego's keyframe positions
};

// The ego's planned route from its start: the first `length` metres (used to size the map).
struct EgoPlan {
  int edge = -1, from_node = -1, lane = 0;  // first lane: `edge` travelled away from `from_node`
  double s = 0;                              // start position along the first lane
  std::vector<int> exits;                    // edge taken at each successive node
  Polyline route;                            // the planned centre line
};
EgoPlan plan_ego(const RoadNetwork& net, Rng& rng, double length);

TrafficResult simulate_traffic(const RoadNetwork& net, const StaticWorld& world, const EgoPlan& ego,
                               int frames, Rng& rng, const TrafficOptions& options = {});

// Ego vehicle footprint (metres): the nuScenes/ST-P3 convention.
constexpr double kEgoLength = 4.084, kEgoWidth = 1.85, kEgoHeight = 1.6;

}  // namespace occ::gen
