#include "scenes/gen/road_network.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace occ::gen {

double RoadNetwork::leaving_heading(int edge, int node) const {
  const RoadEdge& e = edges[size_t(edge)];
  // Heading over the first few metres, so a curved road reads as its tangent at the node.
  const double probe = std::min(6.0, e.center.length() / 2);
  if (e.a == node) return heading_of(e.center.point_at(probe) - e.center.point_at(0));
  const double len = e.center.length();
  return heading_of(e.center.point_at(len - probe) - e.center.point_at(len));
}

Turn RoadNetwork::turn_between(int in_edge, int node, int out_edge) const {
  const double arrival = wrap_angle(leaving_heading(in_edge, node) + kPi);
  const double delta = wrap_angle(leaving_heading(out_edge, node) - arrival);
  if (std::abs(delta) < kPi / 4) return Turn::Straight;
  return delta > 0 ? Turn::Left : Turn::Right;
}

bool RoadNetwork::continues_straight(int e1, int e2, int node) const {
  const double d = std::abs(wrap_angle(leaving_heading(e1, node) - leaving_heading(e2, node)));
  return d > kPi * 150.0 / 180.0;
}

Polyline RoadNetwork::lane(int edge, int from_node, int lane_index) const {
  const RoadEdge& e = edges[size_t(edge)];
  const bool forward = e.a == from_node;
  const Polyline base = forward ? e.center : e.center.reversed();
  const double o = e.median / 2 + (lane_index + 0.5) * e.lane_width;
  const Polyline shifted = base.offset(-o);  // right-hand traffic: lanes right of travel
  const double s_from = e.stop_at(from_node), s_to = e.stop_at(other_node(edge, from_node));
  return shifted.slice(s_from, shifted.length() - s_to);
}

Polyline RoadNetwork::connector(int in_edge, int in_lane, int node, int out_edge,
                                int out_lane) const {
  const Polyline in = lane(in_edge, other_node(in_edge, node), in_lane);
  const Polyline out = lane(out_edge, node, out_lane);
  const Vec2 p0 = in.point_at(in.length()), p3 = out.point_at(0);
  const double h0 = in.heading_at(in.length()), h3 = out.heading_at(0);
  const double turn = std::abs(wrap_angle(h3 - h0));
  const double d = (p3 - p0).norm();
  // Squarer than a circular arc for 90-degree turns, so the car clears the curb corner.
  const double k = d * (0.33 + 0.29 * std::min(1.4, turn / (kPi / 2)));
  return Polyline(cubic_bezier(p0, p0 + k * direction(h0), p3 - k * direction(h3), p3, 14));
}

int RoadNetwork::exit_lane(Turn turn, int in_lane, int out_edge) const {
  const int lanes = edges[size_t(out_edge)].lanes;
  switch (turn) {
    case Turn::Left: return 0;
    case Turn::Right: return lanes - 1;
    case Turn::Straight: return std::min(in_lane, lanes - 1);
  }
  return 0;
}

bool RoadNetwork::turn_allowed(Turn turn, int lane_index, int edge) const {
  const int lanes = edges[size_t(edge)].lanes;
  if (lanes == 1 || turn == Turn::Straight) return true;
  return turn == Turn::Left ? lane_index == 0 : lane_index == lanes - 1;
}

Polyline RoadNetwork::sidewalk_line(int edge, int side, double extra) const {
  const RoadEdge& e = edges[size_t(edge)];
  return e.center.offset(side * (e.half_width() + e.sidewalk / 2 + extra));
}

Polyline RoadNetwork::parking_line(int edge, int side) const {
  const RoadEdge& e = edges[size_t(edge)];
  if (e.parking <= 0) return {};
  return e.center.offset(side * (e.median / 2 + e.lanes * e.lane_width + e.parking / 2));
}

namespace {

bool connected_without(const std::vector<std::pair<int, int>>& ends, const std::vector<bool>& alive,
                       int skip, int node_count) {
  std::vector<std::vector<int>> adj;
  adj.resize(size_t(node_count));
  for (size_t i = 0; i < ends.size(); ++i) {
    if (!alive[i] || int(i) == skip) continue;
    adj[size_t(ends[i].first)].push_back(ends[i].second);
    adj[size_t(ends[i].second)].push_back(ends[i].first);
  }
  std::vector<bool> seen(size_t(node_count), false);
  std::vector<int> stack{0};
  seen[0] = true;
  int count = 1;
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    for (int m : adj[size_t(n)])
      if (!seen[size_t(m)]) {
        seen[size_t(m)] = true;
        ++count;
        stack.push_back(m);
      }
  }
  return count == node_count;
}

}  // namespace

RoadNetwork build_road_network(Rng& rng, const TownOptions& opt) {
  RoadNetwork net;
  const int nx = opt.blocks_x + 1, ny = opt.blocks_y + 1;

  // Step 1: a jittered grid of nodes, centred on the origin.
  std::vector<double> xs{0}, ys{0};
  for (int i = 1; i < nx; ++i) xs.push_back(xs.back() + rng.uniform(opt.block_min, opt.block_max));
  for (int j = 1; j < ny; ++j) ys.push_back(ys.back() + rng.uniform(opt.block_min, opt.block_max));
  const double cx = xs.back() / 2, cy = ys.back() / 2;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      RoadNode n;
      n.pos = Vec2(xs[size_t(i)] - cx + rng.uniform(-opt.jitter, opt.jitter),
                   ys[size_t(j)] - cy + rng.uniform(-opt.jitter, opt.jitter));
      net.nodes.push_back(n);
    }
  auto node_id = [&](int i, int j) { return i * ny + j; };

  // Step 2: candidate streets. Every third grid line is an avenue (two lanes each way, often a
  // median); the others are one-lane streets, many with kerbside parking.
  struct Candidate {
    int a, b;
    bool avenue;
  };
  std::vector<Candidate> cands;
  const int avenue_phase_x = rng.range(0, 2), avenue_phase_y = rng.range(0, 2);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      if (i + 1 < nx) cands.push_back({node_id(i, j), node_id(i + 1, j), j % 3 == avenue_phase_y});
      if (j + 1 < ny) cands.push_back({node_id(i, j), node_id(i, j + 1), i % 3 == avenue_phase_x});
    }

  // Step 3: remove some streets (never an avenue), keeping degree >= 2 and connectivity.
  std::vector<std::pair<int, int>> ends;
  for (const Candidate& c : cands) ends.emplace_back(c.a, c.b);
  std::vector<bool> alive(cands.size(), true);
  std::vector<int> degree(net.nodes.size(), 0);
  for (const Candidate& c : cands) ++degree[size_t(c.a)], ++degree[size_t(c.b)];
  std::vector<size_t> order(cands.size());
  std::iota(order.begin(), order.end(), size_t(0));
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[size_t(rng.range(0, int(i) - 1))]);
  for (size_t idx : order) {
    const Candidate& c = cands[idx];
    if (c.avenue || !rng.chance(opt.remove_edge_prob)) continue;
    if (degree[size_t(c.a)] <= 2 || degree[size_t(c.b)] <= 2) continue;
    if (!connected_without(ends, alive, int(idx), int(net.nodes.size()))) continue;
    alive[idx] = false;
    --degree[size_t(c.a)];
    --degree[size_t(c.b)];
  }

  // Step 4: edge geometry and cross-sections.
  for (size_t idx = 0; idx < cands.size(); ++idx) {
    if (!alive[idx]) continue;
    const Candidate& c = cands[idx];
    RoadEdge e;
    e.a = c.a;
    e.b = c.b;
    const Vec2 pa = net.nodes[size_t(c.a)].pos, pb = net.nodes[size_t(c.b)].pos;
    if (c.avenue) {
      e.lanes = 2;
      e.lane_width = 3.5;
      e.median = rng.chance(0.6) ? rng.uniform(1.5, 2.5) : 0.0;
      e.parking = rng.chance(0.3) ? 2.4 : 0.0;
      e.sidewalk = rng.uniform(2.8, 4.5);
    } else {
      e.lanes = 1;
      e.lane_width = rng.uniform(3.3, 3.8);
      e.parking = rng.chance(0.65) ? 2.4 : 0.0;
      e.sidewalk = rng.uniform(2.2, 3.6);
    }
    if (!c.avenue && rng.chance(opt.curved_edge_prob)) {
      const Vec2 d = pb - pa, n = left_normal(d.normalized());
      const double bulge = rng.uniform(5.0, 11.0) * (rng.chance(0.5) ? 1 : -1);
      e.center = Polyline(cubic_bezier(pa, pa + d / 3 + n * bulge, pb - d / 3 + n * bulge, pb, 24));
    } else {
      e.center = Polyline(std::vector<Vec2>{pa, pb});
    }
    net.edges.push_back(std::move(e));
  }
  for (size_t ei = 0; ei < net.edges.size(); ++ei) {
    net.nodes[size_t(net.edges[ei].a)].edges.push_back(int(ei));
    net.nodes[size_t(net.edges[ei].b)].edges.push_back(int(ei));
  }
  for (size_t ni = 0; ni < net.nodes.size(); ++ni) {
    auto& inc = net.nodes[ni].edges;
    std::sort(inc.begin(), inc.end(), [&](int x, int y) {
      return net.leaving_heading(x, int(ni)) < net.leaving_heading(y, int(ni));
    });
  }

  // Step 5: stop lines and crosswalks. The intersection extends until the crossing roads'
  // sidewalks end (plus room for the curb fillet); the crosswalk follows, then the stop line.
  for (size_t ni = 0; ni < net.nodes.size(); ++ni) {
    const RoadNode& node = net.nodes[ni];
    for (int ei : node.edges) {
      RoadEdge& e = net.edges[size_t(ei)];
      double clear = 0;
      for (int other : node.edges) {
        if (other == ei || net.continues_straight(ei, other, int(ni))) continue;
        const RoadEdge& o = net.edges[size_t(other)];
        const double theta = std::abs(wrap_angle(net.leaving_heading(ei, int(ni)) -
                                                 net.leaving_heading(other, int(ni))));
        clear = std::max(clear, (o.half_width() + o.sidewalk) / std::max(std::sin(theta), 0.6) + 2.5);
      }
      double stop, crosswalk = -1;
      if (node.signalled()) {
        crosswalk = clear + 1.5;
        stop = clear + 4.0;
      } else if (clear > 0) {
        stop = clear;  // a bend: the connector draws the curve
      } else {
        stop = 3.0;  // straight continuation
      }
      (e.a == int(ni) ? e.stop_a : e.stop_b) = stop;
      (e.a == int(ni) ? e.crosswalk_a : e.crosswalk_b) = crosswalk;
    }
  }
  return net;
}

}  // namespace occ::gen
