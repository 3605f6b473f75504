// The town's road graph: intersections (nodes) joined by roads (edges) with lanes, optional
// parking strips and medians, sidewalks and crosswalks. Traffic drives on the right. Geometry is
// in the global map frame (metres, z up). Built once per scene from the scene's seed.
#pragma once

#include <vector>

#include "scenes/gen/geometry.h"
#include "scenes/gen/rng.h"

namespace occ::gen {

struct RoadEdge {
  int a = -1, b = -1;     // node ids; `center` runs from a to b
  Polyline center;
  int lanes = 1;          // lanes per direction
  double lane_width = 3.5;
  double parking = 0;     // parking strip width on each side (0 = none)
  double median = 0;      // raised median width (other_flat), 0 = none
  double sidewalk = 3.5;  // sidewalk width on each side
  // Distances from node a / node b along the centre line.
  double stop_a = 0, stop_b = 0;            // stop line (lanes end, intersection begins)
  double crosswalk_a = -1, crosswalk_b = -1;  // crosswalk centre line, -1 = none (3 m wide)

  double half_width() const { return median / 2 + lanes * lane_width + parking; }
  double stop_at(int node) const { return node == a ? stop_a : stop_b; }
  double crosswalk_at(int node) const { return node == a ? crosswalk_a : crosswalk_b; }
  // Lateral offset (left of a->b) of the centre of lane `lane` (0 = innermost) for traffic
  // travelling a->b (negative: right-hand traffic) or b->a.
  double lane_offset(int lane, bool a_to_b) const {
    const double o = median / 2 + (lane + 0.5) * lane_width;
    return a_to_b ? -o : o;
  }
};

struct RoadNode {
  Vec2 pos = Vec2::Zero();
  std::vector<int> edges;  // incident edges, sorted counter-clockwise by leaving direction
  bool signalled() const { return edges.size() >= 3; }
};

enum class Turn { Straight, Left, Right };

class RoadNetwork {
 public:
  std::vector<RoadNode> nodes;
  std::vector<RoadEdge> edges;

  int other_node(int edge, int node) const {
    return edges[size_t(edge)].a == node ? edges[size_t(edge)].b : edges[size_t(edge)].a;
  }
  // Heading of `edge` leaving `node`.
  double leaving_heading(int edge, int node) const;
  // Turn made when arriving at `node` on `in_edge` and leaving on `out_edge`.
  Turn turn_between(int in_edge, int node, int out_edge) const;

  // Centre line of a lane of `edge` travelled away from `from_node`, between the two stop lines.
  Polyline lane(int edge, int from_node, int lane) const;
  // Smooth path through `node` from the end of an incoming lane to the start of an outgoing one.
  Polyline connector(int in_edge, int in_lane, int node, int out_edge, int out_lane) const;
  // Lane a vehicle takes on `out_edge` after a turn (inner lane for left, outer for right).
  int exit_lane(Turn turn, int in_lane, int out_edge) const;
  // Whether a vehicle in `lane` may make `turn` (no crossing of the other lanes).
  bool turn_allowed(Turn turn, int lane, int edge) const;

  // A line along the sidewalk of `edge` on `side` (+1 left of a->b, -1 right) at `extra`
  // metres beyond the sidewalk's centre line (towards the buildings for extra > 0).
  Polyline sidewalk_line(int edge, int side, double extra = 0) const;
  // Parking strip centre line on `side`, or an empty polyline when the edge has none.
  Polyline parking_line(int edge, int side) const;
  // Side (+1/-1, relative to a->b) that lies to the left of `edge` when leaving `node`.
  int left_side_leaving(int edge, int node) const {
    return edges[size_t(edge)].a == node ? +1 : -1;
  }

  // Whether two edges meeting at `node` continue nearly straight (their fields merge without a
  // curb fillet).
  bool continues_straight(int e1, int e2, int node) const;
};

struct TownOptions {
  int blocks_x = 8, blocks_y = 8;  // nodes = (blocks + 1)^2
  double block_min = 65, block_max = 105;
  double jitter = 9;                 // node position noise, metres
  double remove_edge_prob = 0.16;    // makes T intersections and bends
  double curved_edge_prob = 0.25;    // edges bent into gentle curves
};

// A random town road network: a jittered grid of blocks with some roads removed (T
// intersections, bends) and some roads curved; every node keeps degree >= 2.
RoadNetwork build_road_network(Rng& rng, const TownOptions& options = {});

}  // namespace occ::gen
