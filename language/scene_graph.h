// The scene graph questions and captions are asked about (FACTS.md section 6): the ego ("me")
// and every agent whose box centre lies inside the occupancy grid (what the model can see), with
// class and status as occ_infos.json holds them. Positions are in the ego frame of the sample
// (x forward, y left), so relations are relative to the ego's heading.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ::language {

// 60-degree sectors of the direction from one object to another, measured from the ego's heading
// (x forward): front [-30, 30), front left [30, 90), back left [90, 150), back [150, 210),
// back right [210, 270), front right [270, 330) degrees, counter-clockwise (y left).
enum class Relation { Front, FrontLeft, BackLeft, Back, BackRight, FrontRight };
constexpr int kNumRelations = 6;
std::string_view relation_name(Relation r);  // "front", "front left", ...
std::optional<Relation> parse_relation(std::string_view name);
Relation relation_between(const Eigen::Vector2d& from, const Eigen::Vector2d& to);

// The statuses an agent of this class can have (NuScenes-QA's attribute sets): vehicles moving /
// stopped / parked, pedestrians moving / standing / not standing, cycles with / without rider,
// cones and barriers none. A (class, status) pair outside these is impossible and never asked.
bool status_possible(AgentCategory c, AgentStatus s);
bool has_statuses(AgentCategory c);

struct GraphObject {
  int agent = -1;  // index into Frame::agents
  int track_id = -1;
  AgentCategory category = AgentCategory::Car;
  AgentStatus status = AgentStatus::None;  // None: unknown (no status-based question uses it)
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // box centre, ego frame
  double distance = 0;                                 // from the ego, metres
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s, ego frame
  Trajectory future;                                   // ego frame of the sample
};

struct SceneGraph {
  std::string scene, sample_token;
  std::vector<GraphObject> objects;
  // Agents whose status is impossible for their class (e.g. a parked pedestrian): kept, with the
  // status treated as unknown, and counted here so a report can say so.
  int impossible_statuses = 0;
  int outside_grid = 0;  // agents left out because their centre lies outside the grid
};

SceneGraph build_scene_graph(const Scene& scene, const Frame& frame,
                             const GridSpec& grid = GridSpec::occ3d());

// Answer-vocabulary words (FACTS.md section 6): "construction vehicle", "traffic cone", ...
std::string_view category_words(AgentCategory c);
std::string_view category_plural(AgentCategory c);  // "buses", "pedestrians", ...

}  // namespace occ::language
