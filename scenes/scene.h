// Frames, agents, trajectories and scenes. Every geometric quantity names its frame:
//  - "ego" = the ego frame of the frame's own sample: x forward, y left, z up, origin at the ego
//    (the Occ3D grid is centred on it);
//  - "global" = the world (map) frame;
//  - "lidar" = nuScenes' LiDAR frame (x right, y forward), only at the IO boundary with
//    VAD/OccWorld info files.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace occ {

constexpr int kFutureSteps = 6;          // 6 waypoints ...
constexpr double kStepSeconds = 0.5;     // ... at 0.5 s (2 Hz keyframes)

enum class CoordFrame { Ego, Global, Lidar };
std::string_view coord_frame_name(CoordFrame f);

// VAD one-hot order: right, left, straight.
enum class DrivingCommand { TurnRight = 0, TurnLeft = 1, GoStraight = 2 };
std::string_view command_name(DrivingCommand c);  // "turn right", "turn left", "go straight"
// FACTS.md section 2: from the final cumulative lateral offset in the ego frame (y left):
// y <= -2 m is a right turn, y >= 2 m a left turn, else straight.
DrivingCommand command_from_final_offset(const Eigen::Vector2d& final_waypoint_ego);

// The ten nuScenes detection classes.
enum class AgentCategory {
  Car,
  Truck,
  Bus,
  Trailer,
  ConstructionVehicle,
  Pedestrian,
  Motorcycle,
  Bicycle,
  TrafficCone,
  Barrier
};
constexpr int kNumAgentCategories = 10;
std::string_view category_name(AgentCategory c);  // "car", "construction_vehicle", ...
std::optional<AgentCategory> parse_category(std::string_view name);
// Occ3D class id (1..10) for a detection category.
int category_occ_class(AgentCategory c);
bool is_vehicle(AgentCategory c);  // car, truck, bus, trailer, construction vehicle, motorcycle, bicycle

// nuScenes attributes, as NuScenes-QA names them.
enum class AgentStatus { None, Moving, Stopped, Parked, Standing, NotStanding, WithRider, WithoutRider };
std::string_view status_name(AgentStatus s);  // "moving", "not standing", "with rider", "" for None
std::optional<AgentStatus> parse_status(std::string_view name);

// A 2D trajectory of kFutureSteps cumulative waypoints at 0.5 s spacing, in `frame` (normally
// the ego frame of the frame it belongs to). `valid[t]` is false past the end of a scene.
struct Trajectory {
  CoordFrame frame = CoordFrame::Ego;
  std::vector<Eigen::Vector2d> points;  // cumulative positions, points[t] at (t + 1) * 0.5 s
  std::vector<bool> valid;              // same size as points

  // Per-step offsets (dx, dy), as VAD/OccWorld store them.
  std::vector<Eigen::Vector2d> offsets() const;
  static Trajectory from_offsets(const std::vector<Eigen::Vector2d>& offsets, CoordFrame frame);
};

struct AgentBox {
  int track_id = -1;  // stable across the frames of one scene
  AgentCategory category = AgentCategory::Car;
  AgentStatus status = AgentStatus::None;
  // True when the reader derived `status` from class and velocity (an info without attributes;
  // docs/DATA.md) instead of reading it.
  bool status_derived = false;
  Eigen::Vector3d center_ego = Eigen::Vector3d::Zero();  // box centre, ego frame
  Eigen::Vector3d size = Eigen::Vector3d::Ones();        // length (x), width (y), height (z), metres
  double yaw_ego = 0;                                    // radians about z, ego frame
  Eigen::Vector2d velocity_ego = Eigen::Vector2d::Zero();  // m/s, ego frame
  // False when the source has no velocity for the box (real nuScenes: a few boxes per thousand,
  // NaN in the annotation); velocity_ego is then zero, so motion models treat the box as static.
  bool velocity_known = true;
  Trajectory future;  // cumulative future centre positions, ego frame of this sample
};

// Where Frame::ego_speed comes from (docs/DATA.md, "The VAD / OccWorld dialect").
enum class EgoSpeedSource {
  Recorded,   // stated by the info file or the generator
  CanBus,     // the nuScenes CAN bus velocity of a VAD/OccWorld info
  Poses,      // ego_to_global of the neighbouring frames over their time difference
  EgoFuture,  // the first waypoint of the ego future over 0.5 s (a scene of one frame)
  Unknown     // nothing to derive it from; ego_speed is 0
};
std::string_view speed_source_name(EgoSpeedSource s);  // "recorded", "can_bus", "poses", ...
std::optional<EgoSpeedSource> parse_speed_source(std::string_view name);

struct Frame {
  std::string token;                                            // sample token (folder name in gts/)
  double timestamp = 0;                                         // seconds from scene start
  Eigen::Isometry3d ego_to_global = Eigen::Isometry3d::Identity();
  std::vector<AgentBox> agents;
  Trajectory ego_future;  // the ego's next kFutureSteps positions, ego frame of this sample
  DrivingCommand command = DrivingCommand::GoStraight;
  double ego_speed = 0;  // m/s
  EgoSpeedSource ego_speed_source = EgoSpeedSource::Recorded;
};

struct Scene {
  std::string name;  // folder name in gts/
  std::vector<Frame> frames;  // time-ordered, 2 Hz
};

struct Dataset {
  std::string root;                     // folder holding gts/ and the info file
  std::vector<Scene> scenes;
  std::map<std::string, std::vector<std::string>> splits;  // "train"/"val" -> scene names

  const Scene* find_scene(std::string_view name) const;
  // Scenes of one split, in split order; throws occ::Error when the split is unknown.
  std::vector<const Scene*> split(std::string_view name) const;
};

}  // namespace occ
