#include "language/scene_graph.h"

#include <array>
#include <cmath>

namespace occ::language {
namespace {

constexpr std::array<std::string_view, kNumRelations> kRelationNames = {
    "front", "front left", "back left", "back", "back right", "front right"};

constexpr std::array<std::string_view, kNumAgentCategories> kWords = {
    "car",        "truck",      "bus",     "trailer",      "construction vehicle",
    "pedestrian", "motorcycle", "bicycle", "traffic cone", "barrier"};
constexpr std::array<std::string_view, kNumAgentCategories> kPlurals = {
    "cars",        "trucks",      "buses",    "trailers",      "construction vehicles",
    "pedestrians", "motorcycles", "bicycles", "traffic cones", "barriers"};

}  // namespace

std::string_view relation_name(Relation r) {
  return kRelationNames[size_t(r)];
}

std::optional<Relation> parse_relation(std::string_view name) {
  for (size_t i = 0; i < kRelationNames.size(); ++i)
    if (kRelationNames[i] == name) return Relation(i);
  return std::nullopt;
}

Relation relation_between(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector2d d = to - from;
  double deg = std::atan2(d.y(), d.x()) * 180.0 / M_PI;  // (-180, 180], 0 = ego heading
  deg = std::fmod(deg + 30.0 + 360.0, 360.0);            // front sector starts at 0
  return Relation(std::min(kNumRelations - 1, int(deg / 60.0)));
}

bool has_statuses(AgentCategory c) {
  return c != AgentCategory::TrafficCone && c != AgentCategory::Barrier;
}

bool status_possible(AgentCategory c, AgentStatus s) {
  if (s == AgentStatus::None) return true;
  switch (c) {
    case AgentCategory::Car:
    case AgentCategory::Truck:
    case AgentCategory::Bus:
    case AgentCategory::Trailer:
    case AgentCategory::ConstructionVehicle:
      return s == AgentStatus::Moving || s == AgentStatus::Stopped || s == AgentStatus::Parked;
    case AgentCategory::Pedestrian:
      return s == AgentStatus::Moving || s == AgentStatus::Standing ||
             s == AgentStatus::NotStanding;
    case AgentCategory::Motorcycle:
    case AgentCategory::Bicycle:
      return s == AgentStatus::WithRider || s == AgentStatus::WithoutRider;
    case AgentCategory::TrafficCone:
    case AgentCategory::Barrier:
      return false;
  }
  return false;
}

std::string_view category_words(AgentCategory c) {
  return kWords[size_t(c)];
}
std::string_view category_plural(AgentCategory c) {
  return kPlurals[size_t(c)];
}

SceneGraph build_scene_graph(const Scene& scene, const Frame& frame, const GridSpec& grid) {
  SceneGraph g;
  g.scene = scene.name;
  g.sample_token = frame.token;
  for (size_t i = 0; i < frame.agents.size(); ++i) {
    const AgentBox& a = frame.agents[i];
    if (!grid.locate(a.center_ego.cast<float>())) {
      ++g.outside_grid;
      continue;
    }
    GraphObject o;
    o.agent = int(i);
    o.track_id = a.track_id;
    o.category = a.category;
    o.status = a.status;
    if (!status_possible(a.category, a.status)) {
      o.status = AgentStatus::None;
      ++g.impossible_statuses;
    }
    o.position = a.center_ego.head<2>();
    o.distance = o.position.norm();
    o.velocity = a.velocity_ego;
    o.future = a.future;
    g.objects.push_back(std::move(o));
  }
  return g;
}

}  // namespace occ::language
