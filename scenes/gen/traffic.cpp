#include "scenes/gen/traffic.h"

#include <algorithm>
#include <cmath>

namespace occ::gen {
namespace {

constexpr double kWalkOffset = 0.6;  // pedestrians keep this far right of the sidewalk's centre

// A point on an agent's path where it may have to wait: a signalled stop line (vehicles) or
// the kerb at a crosswalk (pedestrians).
struct Gate {
  double s = 0;
  int node = -1;
  int approach = -1;  // index into the node's edges (vehicles)
  bool pedestrian = false;
  double crossing_length = 0;
  Turn turn = Turn::Straight;  // vehicles: the turn made at this node
  double s_exit = 0;           // vehicles: path position where the intersection ends
};

// A growing path: polyline, its gates, and where the route continues from.
struct Route {
  Polyline path;
  std::vector<Gate> gates;
  int edge = -1, from_node = -1, lane = 0;  // vehicles: the last lane appended
  int side = 1, toward = -1;                // pedestrians: walking along `side` towards `toward`
};

int approach_index(const RoadNetwork& net, int node, int edge) {
  const auto& inc = net.nodes[size_t(node)].edges;
  return int(std::find(inc.begin(), inc.end(), edge) - inc.begin());
}

// Vehicles -----------------------------------------------------------------------------------

struct TurnWeights {
  double left = 0.25, right = 0.25, straight = 0.5;
};

int choose_exit(const RoadNetwork& net, int edge, int node, int lane, Rng& rng, const TurnWeights& w) {
  std::vector<int> options;
  std::vector<double> weights;
  double total = 0;
  for (int out : net.nodes[size_t(node)].edges) {
    if (out == edge) continue;
    const Turn t = net.turn_between(edge, node, out);
    double wt = t == Turn::Left ? w.left : t == Turn::Right ? w.right : w.straight;
    if (!net.turn_allowed(t, lane, edge)) wt = 0;
    options.push_back(out);
    weights.push_back(wt);
    total += wt;
  }
  if (total <= 0) {
    std::fill(weights.begin(), weights.end(), 1.0);
    total = double(weights.size());
  }
  double r = rng.uniform() * total;
  for (size_t i = 0; i < options.size(); ++i) {
    if (r < weights[i]) return options[i];
    r -= weights[i];
  }
  return options.back();
}

void extend_vehicle_route(const RoadNetwork& net, Route& r, int out) {
  const int node = net.other_node(r.edge, r.from_node);
  const Turn t = net.turn_between(r.edge, node, out);
  const int lane = net.exit_lane(t, r.lane, out);
  const double s_gate = r.path.length();
  r.path.append(net.connector(r.edge, r.lane, node, out, lane).points());
  if (net.nodes[size_t(node)].signalled())
    r.gates.push_back({s_gate, node, approach_index(net, node, r.edge), false, 0, t, r.path.length()});
  r.path.append(net.lane(out, node, lane).points());
  r.edge = out;
  r.from_node = node;
  r.lane = lane;
}

Route start_vehicle_route(const RoadNetwork& net, int edge, int from_node, int lane) {
  Route r;
  r.path = net.lane(edge, from_node, lane);
  r.edge = edge;
  r.from_node = from_node;
  r.lane = lane;
  return r;
}

// Pedestrians --------------------------------------------------------------------------------

double walk_end(const RoadNetwork& net, int edge, int node) {
  const RoadEdge& e = net.edges[size_t(edge)];
  const double cw = e.crosswalk_at(node);
  if (cw > 0) return cw;
  return std::max(2.0, e.stop_at(node) - 4.0);
}

// The walking line along `side` of `edge` heading towards `toward`, between the two ends.
Polyline walk_line(const RoadNetwork& net, int edge, int side, int toward) {
  const RoadEdge& e = net.edges[size_t(edge)];
  const bool to_b = toward == e.b;
  const double lat = side * (e.half_width() + e.sidewalk / 2) + (to_b ? -kWalkOffset : kWalkOffset);
  Polyline line = e.center.offset(lat);
  if (!to_b) line = line.reversed();
  const double ratio = line.length() / e.center.length();
  const int from = net.other_node(edge, toward);
  return line.slice(walk_end(net, edge, from) * ratio, line.length() - walk_end(net, edge, toward) * ratio);
}

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Points joining the end A of one walking line to the start B of the next around `node`.
std::vector<Vec2> corner_points(const Vec2& A, const Vec2& dA, const Vec2& B, const Vec2& dB, const Vec2& node) {
  const double cr = cross2(dA, dB);
  if (std::abs(cr) < 0.25) return {A, B};
  const double tA = cross2(B - A, dB) / cr, tB = cross2(B - A, dA) / cr;
  if (tA > 0 && tB < 0) {
    // Inner corner: along the sidewalk to near the corner point C, round it tightly, go on.
    const Vec2 C = A + tA * dA;
    const double r = std::min({2.0, tA, -tB});
    const Vec2 P = C - dA * r, Q = C + dB * r;
    std::vector<Vec2> pts{A};
    for (const Vec2& p : cubic_bezier(P, P + (C - P) * (2.0 / 3), Q + (C - Q) * (2.0 / 3), Q, 6)) pts.push_back(p);
    pts.push_back(B);
    return pts;
  }
  // Outer corner: follow the sidewalk around the node at the walking line's distance.
  const Vec2 A0 = A + std::max(0.0, (node - A).dot(dA)) * dA;
  const Vec2 B0 = B + std::min(0.0, (node - B).dot(dB)) * dB;
  const double a0 = heading_of(A0 - node), a1 = heading_of(B0 - node);
  double delta = wrap_angle(a1 - a0);
  if (cr > 0 && delta < 0) delta += 2 * kPi;
  if (cr < 0 && delta > 0) delta -= 2 * kPi;
  const double r0 = (A0 - node).norm(), r1 = (B0 - node).norm();
  std::vector<Vec2> pts{A};
  for (int i = 0; i <= 10; ++i) {
    const double u = i / 10.0;
    pts.push_back(node + (r0 + (r1 - r0) * u) * direction(a0 + delta * u));
  }
  pts.push_back(B);
  return pts;
}

void extend_pedestrian_route(const RoadNetwork& net, Route& r, Rng& rng) {
  const int n = r.toward;
  const RoadNode& node = net.nodes[size_t(n)];
  const Vec2 A = r.path.point_at(r.path.length());
  if (node.signalled() && rng.chance(0.45)) {
    // Cross this road at its crosswalk, then walk back along the other side.
    const Polyline next = walk_line(net, r.edge, -r.side, net.other_node(r.edge, n));
    const Vec2 B = next.point_at(0);
    const Vec2 dir = (B - A).normalized();
    const Vec2 right(dir.y(), -dir.x());
    r.gates.push_back({r.path.length(), n, -1, true, (B - A).norm()});
    r.path.append(A + right * kWalkOffset);
    r.path.append(B + right * kWalkOffset);
    r.path.append(next.points());
    r.side = -r.side;
    r.toward = net.other_node(r.edge, n);
    return;
  }
  // Turn the corner onto the neighbouring road on this side of the block.
  const auto& inc = node.edges;
  const int idx = approach_index(net, n, r.edge), count = int(inc.size());
  const bool on_left = r.side == net.left_side_leaving(r.edge, n);
  const int next_edge = inc[size_t(on_left ? (idx + 1) % count : (idx + count - 1) % count)];
  const int next_side = on_left ? -net.left_side_leaving(next_edge, n) : net.left_side_leaving(next_edge, n);
  const Polyline next = walk_line(net, next_edge, next_side, net.other_node(next_edge, n));
  const Vec2 dA = direction(r.path.heading_at(r.path.length())), dB = direction(next.heading_at(0));
  r.path.append(corner_points(A, dA, next.point_at(0), dB, node.pos));
  r.path.append(next.points());
  r.edge = next_edge;
  r.side = next_side;
  r.toward = net.other_node(next_edge, n);
}

// Signals ------------------------------------------------------------------------------------

// Actuated signal: green for each group of approaches in turn (opposite approaches together;
// left turns yield to oncoming traffic), skipping groups without demand, all-red clearance
// between phases, and an all-walk phase for pedestrians.
struct Signal {
  static constexpr int kAllRed = -1, kWalk = -2;
  static constexpr double kMinGreen = 4, kMaxGreen = 10, kClearance = 2.5, kWalkTime = 8;
  std::vector<int> group_of;  // approach -> phase group
  std::vector<int> opposite;  // approach -> the opposite approach, or -1
  int phase = kAllRed;
  double t = 0, since_walk = 0;
  int last = 0;
  std::vector<bool> demand;
  bool ped_demand = false;
  int priority = -1;  // group of the ego when it waits here: served next (keeps scenes moving)

  void step(double dt) {
    t += dt;
    if (phase != kWalk) since_walk += dt;
    bool any = false;
    for (bool d : demand) any = any || d;
    if (phase >= 0) {
      const bool yield_to_ego = priority >= 0 && priority != phase && t >= kMinGreen;
      if ((t >= kMinGreen && !demand[size_t(phase)]) || t >= kMaxGreen || yield_to_ego) {
        last = phase;
        phase = kAllRed;
        t = 0;
      }
    } else if (phase == kWalk) {
      if (t >= kWalkTime) {
        phase = kAllRed;
        t = 0;
        since_walk = 0;
      }
    } else if (t >= kClearance) {
      if (priority >= 0) {
        phase = priority;
        t = 0;
      } else if (ped_demand && (since_walk >= 30 || !any)) {
        phase = kWalk;
        t = 0;
      } else if (any) {
        const int n = int(demand.size());
        for (int i = 1; i <= n; ++i) {
          const int k = (last + i) % n;
          if (demand[size_t(k)]) {
            phase = k;
            t = 0;
            break;
          }
        }
      }
    }
  }
  double walk_left() const { return phase == kWalk ? kWalkTime - t : 0; }
};

// Agents -------------------------------------------------------------------------------------

enum class Mover { Vehicle, Pedestrian, Static };

struct Agent {
  AgentTrack track;
  Mover mover = Mover::Static;
  AgentStatus fixed_status = AgentStatus::None;
  bool ego = false;
  Route route;
  size_t next_gate = 0;
  bool committed = false;
  std::vector<int> planned_exits;
  size_t exit_index = 0;
  TurnWeights weights;
  double s = 0, v = 0, v0 = 10, a_max = 1.5, b = 2.5, headway = 1.3, s0 = 2.0, a_lat = 2.5;
  Vec2 pos = Vec2::Zero();
  double yaw = 0;
  Rng rng{0};

  double half_length() const { return track.size.x() / 2; }
  double half_width() const { return track.size.y() / 2; }
  OrientedBox box() const { return {pos, yaw, half_length(), half_width()}; }
  OrientedBox box_at(const Vec2& p, double y) const { return {p, y, half_length(), half_width()}; }
};

void pose_on_path(const Polyline& path, double s, Vec2* pos, double* yaw) {
  *pos = path.point_at(s);
  const Vec2 a = path.point_at(s - 1.0), b = path.point_at(s + 1.0);
  *yaw = (b - a).squaredNorm() > 1e-8 ? heading_of(b - a) : path.heading_at(s);
}

struct VehicleType {
  AgentCategory category;
  Eigen::Vector3d size;
  double v0;
};

VehicleType random_vehicle_size(AgentCategory c, Rng& rng) {
  switch (c) {
    case AgentCategory::Car:
      return {c, {rng.uniform(4.1, 4.9), rng.uniform(1.75, 2.0), rng.uniform(1.45, 1.9)}, rng.uniform(9, 13)};
    case AgentCategory::Truck:
      return {c, {rng.uniform(6.0, 9.0), rng.uniform(2.3, 2.55), rng.uniform(2.6, 3.6)}, rng.uniform(8, 11)};
    case AgentCategory::Bus:
      return {c, {rng.uniform(10.5, 12.2), 2.8, rng.uniform(3.1, 3.5)}, rng.uniform(8, 10)};
    case AgentCategory::Trailer:
      return {c, {rng.uniform(7.5, 10.0), 2.4, rng.uniform(3.0, 3.8)}, 8};
    case AgentCategory::ConstructionVehicle:
      return {c, {rng.uniform(5.0, 6.5), rng.uniform(2.1, 2.5), rng.uniform(2.8, 3.4)}, rng.uniform(5, 7)};
    case AgentCategory::Motorcycle:
      return {c, {rng.uniform(1.9, 2.3), 0.8, 1.55}, rng.uniform(10, 13)};
    case AgentCategory::Bicycle:
      return {c, {rng.uniform(1.65, 1.85), 0.6, 1.7}, rng.uniform(3.5, 5.5)};
    case AgentCategory::Pedestrian:
      return {c, {rng.uniform(0.55, 0.8), rng.uniform(0.55, 0.75), rng.uniform(1.55, 1.9)}, rng.uniform(1.0, 1.6)};
    case AgentCategory::TrafficCone:
      return {c, {0.4, 0.4, rng.uniform(0.6, 0.9)}, 0};
    case AgentCategory::Barrier:
      return {c, {rng.uniform(1.6, 2.4), 0.5, rng.uniform(0.9, 1.2)}, 0};
  }
  return {c, {1, 1, 1}, 0};
}

// Agents bucketed by position (hashed 8 m cells), rebuilt every step, so neighbour queries cost
// O(neighbours) instead of O(agents).
class SpatialHash {
 public:
  static constexpr double kCell = 8.0;
  static constexpr size_t kBuckets = 4096;
  SpatialHash() : buckets_(kBuckets) {}

  template <typename Positions>
  void build(size_t count, Positions&& pos_of) {
    for (auto& b : buckets_) b.clear();
    for (size_t i = 0; i < count; ++i) {
      const Vec2 p = pos_of(i);
      buckets_[bucket(cell(p.x()), cell(p.y()))].push_back(uint32_t(i));
    }
  }
  // Calls fn(index) for agents in cells overlapping the square of half-size r around p (an index
  // may repeat when two cells share a bucket).
  template <typename Fn>
  void query(const Vec2& p, double r, Fn&& fn) const {
    const int x0 = cell(p.x() - r), x1 = cell(p.x() + r), y0 = cell(p.y() - r), y1 = cell(p.y() + r);
    for (int x = x0; x <= x1; ++x)
      for (int y = y0; y <= y1; ++y)
        for (uint32_t i : buckets_[bucket(x, y)]) fn(size_t(i));
  }

 private:
  static int cell(double v) { return int(std::floor(v / kCell)); }
  static size_t bucket(int x, int y) {
    return (uint32_t(x) * 73856093u ^ uint32_t(y) * 19349663u) % kBuckets;
  }
  std::vector<std::vector<uint32_t>> buckets_;
};

// Cells (10 m) within a distance of the ego's planned route: where agents are spawned.
class RouteNeighbourhood {
 public:
  RouteNeighbourhood(const Polyline& route, double radius) {
    const auto& pts = route.points();
    lo_ = hi_ = pts.empty() ? Vec2::Zero() : pts[0];
    for (const Vec2& p : pts) lo_ = lo_.cwiseMin(p), hi_ = hi_.cwiseMax(p);
    lo_ -= Vec2(radius + kCell, radius + kCell);
    hi_ += Vec2(radius + kCell, radius + kCell);
    w_ = int((hi_.x() - lo_.x()) / kCell) + 1;
    h_ = int((hi_.y() - lo_.y()) / kCell) + 1;
    near_.assign(size_t(w_) * size_t(h_), false);
    std::vector<Vec2> samples;
    for (double s = 0; s <= route.length(); s += 4.0) samples.push_back(route.point_at(s));
    const double r = radius + kCell * 0.71;
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x) {
        const Vec2 c = lo_ + Vec2((x + 0.5) * kCell, (y + 0.5) * kCell);
        for (const Vec2& q : samples)
          if ((q - c).squaredNorm() < r * r) {
            near_[size_t(y) * size_t(w_) + size_t(x)] = true;
            break;
          }
      }
  }
  bool contains(const Vec2& p) const {
    const int x = int(std::floor((p.x() - lo_.x()) / kCell)), y = int(std::floor((p.y() - lo_.y()) / kCell));
    return x >= 0 && y >= 0 && x < w_ && y < h_ && near_[size_t(y) * size_t(w_) + size_t(x)];
  }

 private:
  static constexpr double kCell = 10.0;
  Vec2 lo_, hi_;
  int w_ = 0, h_ = 0;
  std::vector<bool> near_;
};

class Simulation {
 public:
  Simulation(const RoadNetwork& net, const StaticWorld& world, const EgoPlan& plan, Rng& rng,
             const TrafficOptions& opt)
      : net_(net), world_(world), plan_(plan), rng_(rng), opt_(opt), near_route_(plan.route, 75.0) {
    signals_.resize(net.nodes.size());
    for (size_t n = 0; n < net.nodes.size(); ++n) {
      Signal& sg = signals_[n];
      const auto& inc = net.nodes[n].edges;
      sg.opposite.assign(inc.size(), -1);
      for (size_t k = 0; k < inc.size(); ++k)
        for (size_t m = 0; m < inc.size(); ++m)
          if (m != k && net.continues_straight(inc[k], inc[m], int(n))) sg.opposite[k] = int(m);
      sg.group_of.assign(inc.size(), -1);
      int groups = 0;
      for (size_t k = 0; k < inc.size(); ++k) {
        if (sg.group_of[k] >= 0) continue;
        sg.group_of[k] = groups;
        const int o = sg.opposite[k];
        if (o >= 0 && sg.opposite[size_t(o)] == int(k) && sg.group_of[size_t(o)] < 0) sg.group_of[size_t(o)] = groups;
        ++groups;
      }
      sg.demand.assign(size_t(groups), false);
      if (!net.nodes[n].signalled()) continue;
      sg.phase = rng_.range(-1, groups - 1);
      sg.last = rng_.range(0, groups - 1);
      sg.t = rng_.uniform(0, 5);
      sg.since_walk = rng_.uniform(0, 30);
    }
  }

  TrafficResult run(int frames) {
    spawn_ego();
    spawn_road_works();
    spawn_sites();
    spawn_parked();
    spawn_moving_vehicles();
    spawn_pedestrians();
    spawn_sidewalk_statics();

    const int warmup = int(std::lround(opt_.warmup_seconds / opt_.dt));
    const int per_frame = int(std::lround(kStepSeconds / opt_.dt));
    const int total = warmup + per_frame * (frames - 1);
    for (int tick = 0; tick <= total; ++tick) {
      if (tick >= warmup && (tick - warmup) % per_frame == 0) record();
      if (tick < total) step();
    }

    TrafficResult out;
    out.ego = agents_[0].track;
    for (size_t i = 1; i < agents_.size(); ++i) out.agents.push_back(std::move(agents_[i].track));
    out.visited.min = out.visited.max = out.ego.samples[0].pos;
    for (const AgentSample& s : out.ego.samples)
      out.visited.min = out.visited.min.cwiseMin(s.pos), out.visited.max = out.visited.max.cwiseMax(s.pos);
    return out;
  }

 private:
  // Spawning ---------------------------------------------------------------------------------

  bool near_route(const Vec2& p, double /*margin*/) const { return near_route_.contains(p); }

  bool is_free(const OrientedBox& b, double margin) const {
    for (const Agent& a : agents_)
      if (a.box().overlaps(b, margin)) return false;
    return true;
  }

  bool clear_of_sidewalk_obstacles(const OrientedBox& b) const {
    for (const OrientedBox& o : world_.sidewalk_obstacles)
      if (o.overlaps(b, 0.15)) return false;
    return true;
  }

  Agent& add_agent(AgentCategory c, const Eigen::Vector3d& size, Mover mover) {
    Agent a;
    a.track.track_id = next_id_++;
    a.track.category = c;
    a.track.size = size;
    a.mover = mover;
    a.rng = rng_.fork(uint64_t(a.track.track_id));
    agents_.push_back(std::move(a));
    return agents_.back();
  }

  void add_static(AgentCategory c, const Eigen::Vector3d& size, const Vec2& p, double yaw, AgentStatus st) {
    Agent& a = add_agent(c, size, Mover::Static);
    a.pos = p;
    a.yaw = yaw;
    a.fixed_status = st;
  }

  void spawn_ego() {
    Agent& ego = add_agent(AgentCategory::Car, {kEgoLength, kEgoWidth, kEgoHeight}, Mover::Vehicle);
    ego.track.track_id = 0;
    --next_id_;
    ego.ego = true;
    ego.route = start_vehicle_route(net_, plan_.edge, plan_.from_node, plan_.lane);
    ego.planned_exits = plan_.exits;
    ego.weights = {0.4, 0.4, 0.2};
    ego.s = plan_.s;
    ego.v0 = rng_.uniform(10.0, 13.0);
    ego.a_max = 2.0;
    ego.b = 2.5;
    ego.a_lat = 2.0;
    ego.v = std::min(ego.v0, rng_.uniform(3.0, 10.0));
    pose_on_path(ego.route.path, ego.s, &ego.pos, &ego.yaw);
  }

  void set_vehicle_params(Agent& a, const VehicleType& t) {
    a.v0 = t.v0;
    a.a_max = a.track.category == AgentCategory::Bus || a.track.category == AgentCategory::Truck ? 1.2 : 1.8;
    a.b = 2.5;
    a.headway = a.rng.uniform(1.0, 1.6);
    a.s0 = 2.0;
  }

  void spawn_moving_vehicles() {
    for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
      const RoadEdge& e = net_.edges[ei];
      for (int from : {e.a, e.b}) {
        for (int lane = 0; lane < e.lanes; ++lane) {
          const Polyline line = net_.lane(int(ei), from, lane);
          double s = rng_.uniform(2, 20);
          while (s < line.length() - 4) {
            const double gap = rng_.uniform(12, 45) / std::max(0.05, opt_.vehicle_density);
            const Vec2 p = line.point_at(s);
            if (near_route(p, 80)) {
              const double r = rng_.uniform();
              AgentCategory c = r < 0.76   ? AgentCategory::Car
                                : r < 0.84 ? AgentCategory::Truck
                                : r < 0.89 ? AgentCategory::Bus
                                : r < 0.94 ? AgentCategory::Motorcycle
                                : r < 0.985 ? AgentCategory::Bicycle
                                            : AgentCategory::ConstructionVehicle;
              VehicleType t = random_vehicle_size(c, rng_);
              Vec2 pos;
              double yaw;
              pose_on_path(line, s, &pos, &yaw);
              const OrientedBox b{pos, yaw, t.size.x() / 2, t.size.y() / 2};
              // Keep the ego's own lane clear ahead at the start, so scenes open with driving.
              const bool ego_lane = int(ei) == plan_.edge && from == plan_.from_node && lane == plan_.lane &&
                                    s > plan_.s - 15 && s < plan_.s + 70;
              if (!ego_lane && (pos - agents_[0].pos).norm() > 14 && is_free(b, 1.0)) {
                Agent& a = add_agent(c, t.size, Mover::Vehicle);
                a.route = start_vehicle_route(net_, int(ei), from, lane);
                a.s = s;
                set_vehicle_params(a, t);
                // Arrive slow enough to stop at the end of the lane if the signal is red.
                const double to_end = line.length() - s - t.size.x() / 2;
                a.v = std::min(a.v0 * a.rng.uniform(0.4, 1.0), std::sqrt(2 * 2.0 * std::max(0.0, to_end - 2)));
                a.pos = pos;
                a.yaw = yaw;
              }
            }
            s += gap;
          }
        }
      }
    }
  }

  void spawn_parked() {
    for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
      const RoadEdge& e = net_.edges[ei];
      if (e.parking <= 0) continue;
      for (int side : {+1, -1}) {
        const Polyline line = net_.parking_line(int(ei), side);
        const double len = line.length();
        double s = e.stop_a + 6 + rng_.uniform(0, 5);
        while (s < len - e.stop_b - 6) {
          const double r = rng_.uniform();
          const AgentCategory c = r < 0.86 ? AgentCategory::Car : r < 0.96 ? AgentCategory::Truck : AgentCategory::Trailer;
          VehicleType t = random_vehicle_size(c, rng_);
          const double occupied = 0.55 * opt_.parked_density;
          const double mid = s + t.size.x() / 2;
          const Vec2 p = line.point_at(mid);
          if (mid + t.size.x() / 2 < len - e.stop_b - 6 && near_route(p, 80) && rng_.chance(occupied)) {
            // Parked in the direction of traffic on that side, nudged towards the kerb.
            double yaw = line.heading_at(mid) + (side > 0 ? kPi : 0.0) + rng_.uniform(-0.03, 0.03);
            const Vec2 kerb = left_normal(direction(line.heading_at(mid))) * double(side);
            const Vec2 c_pos = p + kerb * (c == AgentCategory::Car ? rng_.uniform(0.0, 0.15) : 0.05);
            const OrientedBox b{c_pos, yaw, t.size.x() / 2, t.size.y() / 2};
            if (is_free(b, 0.3)) add_static(c, t.size, c_pos, wrap_angle(yaw), AgentStatus::Parked);
          }
          s += t.size.x() + rng_.uniform(0.8, 5.0);
        }
      }
    }
  }

  // Road works in a parking strip: cones along the lane, barriers at both ends, a machine.
  void spawn_road_works() {
    int works = 0;
    for (size_t ei = 0; ei < net_.edges.size() && works < 3; ++ei) {
      const RoadEdge& e = net_.edges[ei];
      if (e.parking <= 0 || !rng_.chance(0.18)) continue;
      const int side = rng_.chance(0.5) ? 1 : -1;
      const double len = e.center.length();
      const double length = rng_.uniform(16, 28);
      const double s0 = rng_.uniform(e.stop_a + 6, std::max(e.stop_a + 6.5, len - e.stop_b - 6 - length));
      if (s0 + length > len - e.stop_b - 4) continue;
      const double lane_edge = e.median / 2 + e.lanes * e.lane_width;
      const Polyline cone_line = e.center.offset(side * (lane_edge + 0.25));
      const Polyline mid_line = e.center.offset(side * (lane_edge + e.parking / 2));
      const Polyline machine_line = e.center.offset(side * (lane_edge + 1.55));
      if (!near_route(cone_line.point_at(s0), 60)) continue;
      ++works;
      for (double s = s0; s <= s0 + length; s += 3.0) {
        VehicleType t = random_vehicle_size(AgentCategory::TrafficCone, rng_);
        add_static(AgentCategory::TrafficCone, t.size, cone_line.point_at(s), 0, AgentStatus::None);
      }
      for (double s : {s0 - 1.0, s0 + length + 1.0}) {
        VehicleType t = random_vehicle_size(AgentCategory::Barrier, rng_);
        t.size.x() = std::min(t.size.x(), e.parking - 0.2);
        add_static(AgentCategory::Barrier, t.size, mid_line.point_at(s), mid_line.heading_at(s) + kPi / 2,
                   AgentStatus::None);
      }
      VehicleType m = random_vehicle_size(AgentCategory::ConstructionVehicle, rng_);
      m.size.y() = 2.1;
      const double ms = s0 + length / 2;
      add_static(AgentCategory::ConstructionVehicle, m.size, machine_line.point_at(ms),
                 machine_line.heading_at(ms) + (side > 0 ? kPi : 0.0),
                 rng_.chance(0.5) ? AgentStatus::Stopped : AgentStatus::Parked);
    }
  }

  void spawn_sites() {
    for (const SiteArea& site : world_.sites) {
      const OrientedBox& a = site.area;
      if (!near_route(a.center, 80)) continue;
      const Vec2 f = direction(a.yaw), l = left_normal(f);
      const int machines = rng_.range(1, 2);
      for (int i = 0; i < machines + 4; ++i) {
        const bool machine = i < machines;
        const AgentCategory c = machine ? (rng_.chance(0.8) ? AgentCategory::ConstructionVehicle : AgentCategory::Trailer)
                                        : (rng_.chance(0.6) ? AgentCategory::TrafficCone : AgentCategory::Barrier);
        VehicleType t = random_vehicle_size(c, rng_);
        const Vec2 p = a.center + f * rng_.uniform(-a.half_length, a.half_length) * 0.8 +
                       l * rng_.uniform(-a.half_width, a.half_width) * 0.8;
        const double yaw = a.yaw + (rng_.chance(0.5) ? 0 : kPi / 2) + rng_.uniform(-0.2, 0.2);
        const OrientedBox b{p, yaw, t.size.x() / 2, t.size.y() / 2};
        bool inside = true;
        for (const Vec2& q : b.corners()) inside = inside && a.contains(q);
        if (!inside || !is_free(b, 0.5)) continue;
        const AgentStatus st = c == AgentCategory::ConstructionVehicle || c == AgentCategory::Trailer
                                   ? (rng_.chance(0.5) ? AgentStatus::Parked : AgentStatus::Stopped)
                                   : AgentStatus::None;
        add_static(c, t.size, p, yaw, st);
      }
    }
  }

  void spawn_pedestrians() {
    for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
      for (int side : {+1, -1}) {
        for (int toward : {net_.edges[ei].a, net_.edges[ei].b}) {
          const Polyline line = walk_line(net_, int(ei), side, toward);
          double s = rng_.uniform(1, 25);
          while (s < line.length() - 2) {
            const Vec2 p = line.point_at(s);
            if (near_route(p, 70)) {
              VehicleType t = random_vehicle_size(AgentCategory::Pedestrian, rng_);
              Vec2 pos;
              double yaw;
              pose_on_path(line, s, &pos, &yaw);
              if (is_free(OrientedBox{pos, yaw, t.size.x() / 2, t.size.y() / 2}, 0.4)) {
                Agent& a = add_agent(AgentCategory::Pedestrian, t.size, Mover::Pedestrian);
                a.route.path = line;
                a.route.edge = int(ei);
                a.route.side = side;
                a.route.toward = toward;
                a.s = s;
                a.v0 = t.v0;
                a.v = t.v0 * a.rng.uniform(0.5, 1.0);
                a.a_max = 1.0;
                a.b = 1.5;
                a.headway = 0.8;
                a.s0 = 0.5;
                a.a_lat = 10;
                a.pos = pos;
                a.yaw = yaw;
              }
            }
            s += rng_.uniform(10, 40) / std::max(0.05, opt_.pedestrian_density);
          }
        }
      }
    }
  }

  // Standing and sitting pedestrians and parked cycles at the building side of sidewalks.
  void spawn_sidewalk_statics() {
    for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
      const RoadEdge& e = net_.edges[ei];
      for (int side : {+1, -1}) {
        const Polyline line = net_.sidewalk_line(int(ei), side, e.sidewalk / 2 - 0.6);
        const double len = line.length();
        double s = e.stop_a + rng_.uniform(2, 20);
        while (s < len - e.stop_b - 2) {
          const Vec2 p = line.point_at(s);
          const double heading = line.heading_at(s);
          s += rng_.uniform(8, 30);
          if (!near_route(p, 70)) continue;
          const double r = rng_.uniform();
          AgentCategory c;
          AgentStatus st;
          double yaw = heading + (rng_.chance(0.5) ? 0 : kPi);
          if (r < 0.45) {
            c = AgentCategory::Pedestrian, st = AgentStatus::Standing;
            yaw += rng_.uniform(-kPi, kPi);
          } else if (r < 0.6) {
            c = AgentCategory::Pedestrian, st = AgentStatus::NotStanding;
          } else if (r < 0.85) {
            c = AgentCategory::Bicycle, st = AgentStatus::WithoutRider;
          } else {
            c = AgentCategory::Motorcycle, st = AgentStatus::WithoutRider;
          }
          const int group = c == AgentCategory::Pedestrian ? 1 : rng_.range(1, 3);
          for (int g = 0; g < group; ++g) {
            VehicleType t = random_vehicle_size(c, rng_);
            if (st == AgentStatus::NotStanding) t.size.z() = rng_.uniform(1.0, 1.3);
            if (st == AgentStatus::WithoutRider) t.size.z() = c == AgentCategory::Bicycle ? 1.1 : 1.25;
            const double sq = s - 8 + g * (t.size.x() + 0.4);
            if (sq < e.stop_a + 2 || sq > len - e.stop_b - 2) continue;  // not into the corners
            const Vec2 q = line.point_at(sq);
            const OrientedBox b{q, yaw, t.size.x() / 2, t.size.y() / 2};
            if (clear_of_sidewalk_obstacles(b) && is_free(b, 0.3)) add_static(c, t.size, q, wrap_angle(yaw), st);
          }
        }
      }
    }
  }

  // Stepping ---------------------------------------------------------------------------------

  void update_demand() {
    for (Signal& sg : signals_) {
      std::fill(sg.demand.begin(), sg.demand.end(), false);
      sg.ped_demand = false;
      sg.priority = -1;
    }
    for (const Agent& a : agents_) {
      if (a.mover == Mover::Static || a.next_gate >= a.route.gates.size()) continue;
      const Gate& g = a.route.gates[a.next_gate];
      const double d = g.s - a.s;
      Signal& sg = signals_[size_t(g.node)];
      if (g.pedestrian) {
        if (d < 2.0) sg.ped_demand = true;
      } else if (d < 40.0) {
        sg.demand[size_t(sg.group_of[size_t(g.approach)])] = true;
        if (a.ego) sg.priority = sg.group_of[size_t(g.approach)];
      }
    }
  }

  bool gate_open(const Agent& a, const Gate& g) const {
    const Signal& sg = signals_[size_t(g.node)];
    if (g.pedestrian) return sg.phase == Signal::kWalk && sg.walk_left() > g.crossing_length / a.v0 + 1.0;
    if (sg.phase != sg.group_of[size_t(g.approach)]) return false;
    if (g.turn != Turn::Left) return true;
    // A left turn waits for a gap in oncoming traffic (approaching or inside the intersection).
    const int opp = sg.opposite[size_t(g.approach)];
    if (opp < 0) return true;
    for (const Agent& o : agents_) {
      if (o.mover != Mover::Vehicle || &o == &a) continue;
      const auto& gates = o.route.gates;
      if (o.next_gate < gates.size()) {
        const Gate& og = gates[o.next_gate];
        // Oncoming and due within ~4 s (stopped oncoming cars leave the gap open).
        if (og.node == g.node && og.approach == opp && og.turn != Turn::Left && o.v > 1.0 &&
            og.s - o.s < 4.0 * o.v + 5.0)
          return false;
      }
      if (o.next_gate > 0 && o.next_gate - 1 < gates.size()) {
        const Gate& pg = gates[o.next_gate - 1];
        if (pg.node == g.node && pg.approach == opp && pg.turn != Turn::Left && o.v > 0.5 && o.s < pg.s_exit + 3)
          return false;
      }
    }
    return true;
  }

  void ensure_path(Agent& a) {
    const double need = a.mover == Mover::Vehicle ? 80.0 : 12.0;
    while (a.route.path.length() - a.s < need) {
      if (a.mover == Mover::Vehicle) {
        const int node = net_.other_node(a.route.edge, a.route.from_node);
        int out;
        if (a.exit_index < a.planned_exits.size()) {
          out = a.planned_exits[a.exit_index++];
        } else {
          out = choose_exit(net_, a.route.edge, node, a.route.lane, a.rng, a.weights);
        }
        extend_vehicle_route(net_, a.route, out);
      } else {
        extend_pedestrian_route(net_, a.route, a.rng);
      }
    }
  }

  double acceleration(Agent& a, size_t self) {
    const bool ped = a.mover == Mover::Pedestrian;
    const double v = a.v;
    double acc = a.a_max * (1 - std::pow(v / a.v0, 4));
    auto interact = [&](double gap, double v_lead) {
      const double dv = v - v_lead;
      const double s_star = a.s0 + std::max(0.0, v * a.headway + v * dv / (2 * std::sqrt(a.a_max * a.b)));
      gap = std::max(gap, 0.05);
      acc = std::min(acc, a.a_max * (1 - std::pow(v / a.v0, 4) - (s_star / gap) * (s_star / gap)));
    };

    // Step 1: the next gate, when closed and not yet committed to.
    if (a.next_gate < a.route.gates.size()) {
      const Gate& g = a.route.gates[a.next_gate];
      const double d = g.s - a.s - a.half_length();
      const bool open = gate_open(a, g);
      // Commit once close to an open gate (then a signal change no longer stops the agent in
      // the intersection); a closed gate not yet committed to is a stop line.
      if (!a.committed && open && (ped ? d < 0.5 : d < v * v / 6.0 + 2.0)) a.committed = true;
      if (!a.committed && !open && d < 60) interact(d, 0.0);
    }

    // Step 2: anything in the corridor ahead along the path.
    const double look = ped ? 2.5 + v * 2.0 : 10.0 + v * 3.5;
    const double step = ped ? 0.25 : 0.8;
    const double margin = a.half_width() + (ped ? 0.1 : 0.3);
    candidates_.clear();
    hash_.query(a.pos, look + a.half_length() + margin + 10.0, [&](size_t j) {
      if (j == self) return;
      const Agent& o = agents_[j];
      const double reach = look + a.half_length() + o.track.size.head<2>().norm() / 2 + margin;
      if ((o.pos - a.pos).squaredNorm() < reach * reach) candidates_.push_back(j);
    });
    std::sort(candidates_.begin(), candidates_.end());
    candidates_.erase(std::unique(candidates_.begin(), candidates_.end()), candidates_.end());
    if (!candidates_.empty()) {
      for (double d = a.half_length() * 0.5; d <= a.half_length() + look; d += step) {
        const Vec2 q = a.route.path.point_at(a.s + d);
        bool hit = false;
        for (size_t j : candidates_) {
          const Agent& o = agents_[j];
          // Where the other agent is now, or will be within ~1.5 s if it keeps going straight:
          // crossing traffic is seen before it is in the way.
          bool in_way = o.box().contains(q, margin);
          if (!in_way && o.v > 0.5) {
            for (double tau : {0.75, 1.5}) {
              const OrientedBox ahead = o.box_at(o.pos + direction(o.yaw) * (o.v * tau), o.yaw);
              if (ahead.contains(q, margin) && d - a.half_length() < v * tau + 4.0) in_way = true;
            }
          }
          if (!in_way) continue;
          const double v_lead = std::max(0.0, o.v * std::cos(o.yaw - a.yaw));
          interact(d - a.half_length() - (ped ? 0.1 : 0.3), o.mover == Mover::Static ? 0.0 : v_lead);
          hit = true;
        }
        if (hit) break;
      }
    }

    // Step 3: curves ahead (vehicles): slow to keep lateral acceleration under a_lat.
    if (!ped) {
      for (double d = 0; d <= look + 10; d += 2.0) {
        const double k = std::abs(a.route.path.curvature_at(a.s + d, 2.5));
        if (k < 1e-3) continue;
        const double v_lim = std::sqrt(a.a_lat / k);
        if (v <= v_lim) continue;
        acc = std::min(acc, (v_lim * v_lim - v * v) / (2 * std::max(d, 1.0)));
      }
    }
    return std::clamp(acc, -7.0, a.a_max);
  }

  void step() {
    const double dt = opt_.dt;
    update_demand();
    for (Signal& sg : signals_)
      if (!sg.demand.empty()) sg.step(dt);
    hash_.build(agents_.size(), [&](size_t i) { return agents_[i].pos; });
    for (size_t i = 0; i < agents_.size(); ++i) {
      Agent& a = agents_[i];
      if (a.mover == Mover::Static) continue;
      ensure_path(a);
      const double acc = acceleration(a, i);
      const double v_new = std::clamp(a.v + acc * dt, 0.0, std::max(a.v0, a.v));
      const double s_new = a.s + v_new * dt;
      Vec2 p;
      double yaw;
      pose_on_path(a.route.path, s_new, &p, &yaw);
      // Step 4: the move is taken only if it leaves every other agent untouched.
      const OrientedBox nb = a.box_at(p, yaw);
      // Agents move at most ~1.5 m per step, so an 8 m pad around the box finds every neighbour.
      bool blocked = false;
      hash_.query(p, nb.bounding_radius() + 8.0, [&](size_t j) {
        if (!blocked && j != i && agents_[j].box().overlaps(nb, 0.05)) blocked = true;
      });
      if (blocked) {
        a.v = 0;
        continue;
      }
      a.s = s_new;
      a.v = v_new;
      a.pos = p;
      a.yaw = yaw;
      while (a.next_gate < a.route.gates.size() && a.s - a.half_length() > a.route.gates[a.next_gate].s) {
        ++a.next_gate;
        a.committed = false;
      }
    }
  }

  void record() {
    for (Agent& a : agents_) {
      AgentSample s;
      s.pos = a.pos;
      s.yaw = wrap_angle(a.yaw);
      s.speed = a.v;
      s.velocity = direction(a.yaw) * a.v;
      if (a.mover == Mover::Static) {
        s.status = a.fixed_status;
      } else if (a.mover == Mover::Pedestrian) {
        s.status = a.v > 0.2 ? AgentStatus::Moving : AgentStatus::Standing;
      } else if (a.track.category == AgentCategory::Bicycle || a.track.category == AgentCategory::Motorcycle) {
        s.status = AgentStatus::WithRider;
      } else {
        s.status = a.v > 0.3 ? AgentStatus::Moving : AgentStatus::Stopped;
      }
      a.track.samples.push_back(s);
    }
  }

  const RoadNetwork& net_;
  const StaticWorld& world_;
  const EgoPlan& plan_;
  Rng& rng_;
  TrafficOptions opt_;
  std::vector<Signal> signals_;
  std::vector<Agent> agents_;
  std::vector<size_t> candidates_;
  RouteNeighbourhood near_route_;
  SpatialHash hash_;
  int next_id_ = 1;
};

}  // namespace

EgoPlan plan_ego(const RoadNetwork& net, Rng& rng, double length) {
  // Start on a street near the town centre, so the route stays well inside the town.
  std::vector<int> central;
  for (size_t ei = 0; ei < net.edges.size(); ++ei)
    if (net.edges[ei].center.point_at(net.edges[ei].center.length() / 2).norm() < 130) central.push_back(int(ei));
  if (central.empty()) central.push_back(0);
  EgoPlan plan;
  plan.edge = central[size_t(rng.range(0, int(central.size()) - 1))];
  const RoadEdge& e = net.edges[size_t(plan.edge)];
  plan.from_node = rng.chance(0.5) ? e.a : e.b;
  plan.lane = rng.range(0, e.lanes - 1);
  Route r = start_vehicle_route(net, plan.edge, plan.from_node, plan.lane);
  plan.s = r.path.length() * rng.uniform(0.0, 0.15);
  const TurnWeights w{0.4, 0.4, 0.2};
  while (r.path.length() - plan.s < length) {
    const int node = net.other_node(r.edge, r.from_node);
    const int out = choose_exit(net, r.edge, node, r.lane, rng, w);
    plan.exits.push_back(out);
    extend_vehicle_route(net, r, out);
  }
  plan.route = r.path.slice(plan.s, plan.s + length);
  return plan;
}

TrafficResult simulate_traffic(const RoadNetwork& net, const StaticWorld& world, const EgoPlan& ego,
                               int frames, Rng& rng, const TrafficOptions& options) {
  Simulation sim(net, world, ego, rng, options);
  return sim.run(frames);
}

}  // namespace occ::gen
