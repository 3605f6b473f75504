#include "scenes/scene.h"

#include <array>

#include "scenes/classes.h"
#include "scenes/error.h"

namespace occ {
namespace {

constexpr std::array<std::string_view, kNumAgentCategories> kCategoryNames = {
    "car",        "truck",      "bus",     "trailer",      "construction_vehicle",
    "pedestrian", "motorcycle", "bicycle", "traffic_cone", "barrier"};

constexpr std::array<int, kNumAgentCategories> kCategoryClass = {
    int(OccClass::Car),        int(OccClass::Truck),      int(OccClass::Bus),
    int(OccClass::Trailer),    int(OccClass::ConstructionVehicle),
    int(OccClass::Pedestrian), int(OccClass::Motorcycle), int(OccClass::Bicycle),
    int(OccClass::TrafficCone), int(OccClass::Barrier)};

constexpr std::array<std::string_view, 8> kStatusNames = {
    "", "moving", "stopped", "parked", "standing", "not standing", "with rider", "without rider"};

constexpr std::array<std::string_view, 5> kSpeedSourceNames = {"recorded", "can_bus", "poses",
                                                               "ego_future", "unknown"};

}  // namespace

std::string_view coord_frame_name(CoordFrame f) {
  switch (f) {
    case CoordFrame::Ego: return "ego";
    case CoordFrame::Global: return "global";
    case CoordFrame::Lidar: return "lidar";
  }
  return "ego";
}

std::string_view command_name(DrivingCommand c) {
  switch (c) {
    case DrivingCommand::TurnRight: return "turn right";
    case DrivingCommand::TurnLeft: return "turn left";
    case DrivingCommand::GoStraight: return "go straight";
  }
  return "go straight";
}

DrivingCommand command_from_final_offset(const Eigen::Vector2d& final_waypoint_ego) {
  if (final_waypoint_ego.y() <= -2.0) return DrivingCommand::TurnRight;
  if (final_waypoint_ego.y() >= 2.0) return DrivingCommand::TurnLeft;
  return DrivingCommand::GoStraight;
}

std::string_view category_name(AgentCategory c) { return kCategoryNames[size_t(c)]; }

std::optional<AgentCategory> parse_category(std::string_view name) {
  for (size_t i = 0; i < kCategoryNames.size(); ++i)
    if (kCategoryNames[i] == name) return AgentCategory(i);
  if (name == "construction vehicle") return AgentCategory::ConstructionVehicle;
  if (name == "traffic cone") return AgentCategory::TrafficCone;
  return std::nullopt;
}

int category_occ_class(AgentCategory c) { return kCategoryClass[size_t(c)]; }

bool is_vehicle(AgentCategory c) {
  return c != AgentCategory::Pedestrian && c != AgentCategory::TrafficCone &&
         c != AgentCategory::Barrier;
}

std::string_view status_name(AgentStatus s) { return kStatusNames[size_t(s)]; }

std::optional<AgentStatus> parse_status(std::string_view name) {
  for (size_t i = 0; i < kStatusNames.size(); ++i)
    if (kStatusNames[i] == name) return AgentStatus(i);
  if (name == "not_standing") return AgentStatus::NotStanding;
  if (name == "with_rider") return AgentStatus::WithRider;
  if (name == "without_rider") return AgentStatus::WithoutRider;
  if (name == "none") return AgentStatus::None;
  return std::nullopt;
}

std::string_view speed_source_name(EgoSpeedSource s) { return kSpeedSourceNames[size_t(s)]; }

std::optional<EgoSpeedSource> parse_speed_source(std::string_view name) {
  for (size_t i = 0; i < kSpeedSourceNames.size(); ++i)
    if (kSpeedSourceNames[i] == name) return EgoSpeedSource(i);
  return std::nullopt;
}

std::vector<Eigen::Vector2d> Trajectory::offsets() const {
  std::vector<Eigen::Vector2d> out(points.size());
  Eigen::Vector2d prev = Eigen::Vector2d::Zero();
  for (size_t t = 0; t < points.size(); ++t) {
    out[t] = points[t] - prev;
    prev = points[t];
  }
  return out;
}

Trajectory Trajectory::from_offsets(const std::vector<Eigen::Vector2d>& offsets, CoordFrame frame) {
  Trajectory tr;
  tr.frame = frame;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& d : offsets) {
    sum += d;
    tr.points.push_back(sum);
  }
  tr.valid.assign(tr.points.size(), true);
  return tr;
}

const Scene* Dataset::find_scene(std::string_view name) const {
  for (const auto& s : scenes)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<const Scene*> Dataset::split(std::string_view name) const {
  auto it = splits.find(std::string(name));
  if (it == splits.end()) throw Error(root, "dataset has no split '" + std::string(name) + "'");
  std::vector<const Scene*> out;
  for (const auto& scene_name : it->second) {
    const Scene* s = find_scene(scene_name);
    if (!s) throw Error(root, "split '" + std::string(name) + "' names unknown scene " + scene_name);
    out.push_back(s);
  }
  return out;
}

}  // namespace occ
