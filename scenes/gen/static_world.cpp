#include "scenes/gen/static_world.h"

#include <algorithm>
#include <cmath>

#include "scenes/classes.h"

namespace occ::gen {
namespace {

constexpr uint8_t kManmade = uint8_t(OccClass::Manmade);
constexpr uint8_t kVegetation = uint8_t(OccClass::Vegetation);
constexpr uint8_t kTerrain = uint8_t(OccClass::Terrain);
constexpr uint8_t kOtherFlat = uint8_t(OccClass::OtherFlat);
constexpr uint8_t kDriveable = uint8_t(OccClass::DriveableSurface);
constexpr uint8_t kOthers = uint8_t(OccClass::Others);

// Polynomial smooth minimum: equals min(a, b) when they differ by more than k.
double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

StaticObject box_object(uint8_t cls, const Vec2& c, double yaw, double length, double width,
                        double z0, double z1) {
  StaticObject o;
  o.occ_class = cls;
  o.footprint = OrientedBox{c, yaw, length / 2, width / 2};
  o.z0 = z0;
  o.z1 = z1;
  return o;
}

StaticObject ellipsoid(uint8_t cls, const Vec2& c, double radius, double z0, double z1) {
  StaticObject o;
  o.shape = StaticObject::Shape::Ellipsoid;
  o.occ_class = cls;
  o.footprint = OrientedBox{c, 0, radius, radius};
  o.z0 = z0;
  o.z1 = z1;
  return o;
}

}  // namespace

RoadField::RoadField(const RoadNetwork& net) : net_(net) {
  straight_pairs_.resize(net.edges.size());
  for (size_t ni = 0; ni < net.nodes.size(); ++ni) {
    const auto& inc = net.nodes[ni].edges;
    for (int e1 : inc)
      for (int e2 : inc)
        if (e1 != e2 && net.continues_straight(e1, e2, int(ni)))
          straight_pairs_[size_t(e1)].push_back(e2);
  }
  for (const RoadEdge& e : net.edges) {
    Vec2 lo = e.center.points()[0], hi = lo;
    for (const Vec2& p : e.center.points()) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double reach = e.half_width() + e.sidewalk + 40.0;
    box_min_.push_back(lo - Vec2(reach, reach));
    box_max_.push_back(hi + Vec2(reach, reach));
  }
}

double RoadField::combine(double v1, int e1, double v2, int e2) const {
  if (e2 < 0) return v1;
  const auto& straight = straight_pairs_[size_t(e1)];
  if (std::find(straight.begin(), straight.end(), e2) != straight.end()) return std::min(v1, v2);
  return smooth_min(v1, v2, kFillet);
}

RoadFieldValue RoadField::at(const Vec2& p) const {
  double v1 = 1e9, v2 = 1e9;
  int e1 = -1, e2 = -1;
  for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
    if (p.x() < box_min_[ei].x() || p.y() < box_min_[ei].y() || p.x() > box_max_[ei].x() ||
        p.y() > box_max_[ei].y())
      continue;
    const RoadEdge& e = net_.edges[ei];
    const auto& pts = e.center.points();
    double d = 1e9;
    for (size_t i = 0; i + 1 < pts.size(); ++i)
      d = std::min(d, distance_to_segment(p, pts[i], pts[i + 1]));
    const double v = d - e.half_width();
    if (v < v1) {
      v2 = v1, e2 = e1;
      v1 = v, e1 = int(ei);
    } else if (v < v2) {
      v2 = v, e2 = int(ei);
    }
  }
  if (e1 < 0) return {};
  return {combine(v1, e1, v2, e2), e1, v1, v2, e1, e2};
}

bool RoadField::is_interior(const Vec2& p, double margin) const {
  // Outside the road and outside both nearest roads' sidewalk bands (where a wide and a narrow
  // sidewalk meet at a corner, the wider one wins).
  const RoadFieldValue f = at(p);
  if (f.edge < 0) return true;
  if (f.value < 0) return false;
  if (f.value < net_.edges[size_t(f.e1)].sidewalk + margin) return false;
  return f.e2 < 0 || f.v2 >= net_.edges[size_t(f.e2)].sidewalk + margin;
}

namespace {

class Layout {
 public:
  Layout(const RoadNetwork& net, const Region& region, Rng& rng, const TownStyle& style)
      : net_(net), field_(net), region_(region), rng_(rng), st_(style) {}

  StaticWorld run() {
    for (size_t ei = 0; ei < net_.edges.size(); ++ei) {
      if (!edge_near_region(int(ei))) continue;
      street_furniture(int(ei));
      for (int side : {+1, -1}) lots(int(ei), side);
    }
    traffic_lights();
    fill_interiors();
    return std::move(world_);
  }

 private:
  bool edge_near_region(int ei) const {
    for (const Vec2& p : net_.edges[size_t(ei)].center.points())
      if (region_.contains(p, 60)) return true;
    const auto& pts = net_.edges[size_t(ei)].center.points();
    for (size_t i = 0; i + 1 < pts.size(); ++i)
      if (region_.contains((pts[i] + pts[i + 1]) / 2, 60)) return true;
    return false;
  }

  // A footprint is free when every sample of it lies beyond the sidewalks and it clears the
  // structures placed so far.
  bool footprint_free(const OrientedBox& b, double margin) {
    if (!region_.contains(b.center, 20)) return false;
    for (const OrientedBox& o : solids_)
      if (o.overlaps(b, margin)) return false;
    const Vec2 f = direction(b.yaw), l = left_normal(f);
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j) {
        const Vec2 p = b.center + f * (b.half_length * i / 2.0) + l * (b.half_width * j / 2.0);
        if (!field_.is_interior(p, 0.3)) return false;
      }
    return true;
  }

  void add_solid(StaticObject o) {
    solids_.push_back(o.footprint);
    world_.objects.push_back(o);
  }

  void add_tree(const Vec2& p, double crown_radius, double crown_bottom, double crown_top) {
    world_.columns.push_back({p, kVegetation, crown_bottom + 0.4});
    const double top = crown_bottom + (crown_top - crown_bottom) * st_.crown_stretch;
    world_.objects.push_back(
        ellipsoid(kVegetation, p, crown_radius * st_.crown_scale, crown_bottom, top));
  }

  // Trees in pits and lamp posts at the kerb side of the sidewalk.
  void street_furniture(int ei) {
    const RoadEdge& e = net_.edges[size_t(ei)];
    const double s0 = e.stop_a + 2, s1 = e.center.length() - e.stop_b - 2;
    for (int side : {+1, -1}) {
      const Polyline kerb = e.center.offset(side * (e.half_width() + 0.55));
      if (rng_.chance(st_.street_tree_chance)) {
        const double spacing = rng_.uniform(st_.tree_spacing_lo, st_.tree_spacing_hi);
        const double bottom = e.parking > 0 ? 2.8 : 4.2;
        for (double s = s0 + rng_.uniform(0, spacing); s < s1; s += spacing) {
          const Vec2 p = kerb.point_at(s);
          if (!region_.contains(p, 50)) continue;
          add_tree(p, rng_.uniform(1.6, 2.5), bottom, bottom + rng_.uniform(2.8, 4.5));
          world_.sidewalk_obstacles.push_back(OrientedBox{p, 0, 0.6, 0.6});
        }
      }
      const double lamp_spacing = rng_.uniform(st_.lamp_spacing_lo, st_.lamp_spacing_hi);
      for (double s = s0 + rng_.uniform(0, lamp_spacing); s < s1; s += lamp_spacing) {
        const Vec2 p = kerb.point_at(s) + direction(e.center.heading_at(s)) * 1.5;
        if (!region_.contains(p, 50)) continue;
        world_.columns.push_back({p, kManmade, rng_.uniform(6, 9)});
        world_.sidewalk_obstacles.push_back(OrientedBox{p, 0, 0.5, 0.5});
      }
      // Occasional bins and benches (class "others") at the building side of the sidewalk.
      const Polyline outer = e.center.offset(side * (e.half_width() + e.sidewalk - 0.45));
      for (double s = s0 + rng_.uniform(5, 30); s < s1; s += rng_.uniform(20, 45)) {
        const Vec2 p = outer.point_at(s);
        if (!region_.contains(p, 50)) continue;
        const double yaw = outer.heading_at(s);
        const bool bench = rng_.chance(0.5);
        world_.objects.push_back(
            box_object(kOthers, p, yaw, bench ? 1.8 : 0.6, 0.6, 0, bench ? 0.8 : 1.0));
        world_.sidewalk_obstacles.push_back(OrientedBox{p, yaw, bench ? 1.1 : 0.5, 0.5});
      }
    }
  }

  void traffic_lights() {
    for (size_t ni = 0; ni < net_.nodes.size(); ++ni) {
      const RoadNode& n = net_.nodes[ni];
      if (!n.signalled() || !region_.contains(n.pos, 60)) continue;
      for (int ei : n.edges) {
        const RoadEdge& e = net_.edges[size_t(ei)];
        // On the approach's right kerb, just before the crosswalk.
        const bool from_a = e.a == int(ni);
        const double s_node = e.crosswalk_at(int(ni)) + 2.2;
        const double s = from_a ? s_node : e.center.length() - s_node;
        const int right_side = from_a ? +1 : -1;  // right of the traffic arriving at the node
        const Vec2 p = e.center.offset(right_side * (e.half_width() + 0.5)).point_at(s);
        world_.columns.push_back({p, kManmade, 5.5});
        world_.sidewalk_obstacles.push_back(OrientedBox{p, 0, 0.5, 0.5});
      }
    }
  }

  // Lots along one side of a road: buildings, front gardens, walls and fences, plazas, parks and
  // the odd construction site.
  void lots(int ei, int side) {
    const RoadEdge& e = net_.edges[size_t(ei)];
    const double outer = e.half_width() + e.sidewalk;
    const Polyline front = e.center.offset(side * outer);
    const double len = front.length();
    double s = rng_.uniform(0, 6);
    while (s < len) {
      const double lot = rng_.uniform(12, 30);
      const double mid = s + lot / 2;
      s += lot;
      if (mid > len) break;
      const Vec2 p = front.point_at(mid);
      if (!region_.contains(p, 30)) continue;
      const double yaw = front.heading_at(mid);
      const Vec2 out = left_normal(direction(yaw)) * double(side);
      const double kind = rng_.uniform();
      const double b = st_.building_share, g = b + st_.garden_share, w = g + st_.wall_share;
      if (kind < b) {
        building(p, out, yaw, lot);
      } else if (kind < g) {
        garden(p, out, yaw, lot);
      } else if (kind < w) {
        wall_or_fence(p, out, yaw, lot);
      } else if (kind < w + st_.plaza_share) {
        plaza(p, out, yaw, lot);
      } else {
        construction_site(p, out, yaw, lot);
      }
    }
  }

  void building(const Vec2& p, const Vec2& out, double yaw, double lot) {
    const double frontage = lot - rng_.uniform(1.0, std::max(1.2, st_.gap_hi));
    const double depth = rng_.uniform(st_.depth_lo, st_.depth_hi);
    const double setback = rng_.uniform(0.4, st_.setback_hi);
    const double height = rng_.chance(st_.low_rise) ? rng_.uniform(3.0, 4.5)
                                                    : rng_.uniform(st_.height_lo, st_.height_hi);
    const OrientedBox fp{p + out * (setback + depth / 2), yaw, frontage / 2, depth / 2};
    if (!footprint_free(fp, 0.8)) return;
    StaticObject o = box_object(kManmade, fp.center, yaw, frontage, depth, 0, height);
    o.hollow = true;
    add_solid(o);
    if (setback > 1.6) {
      const Vec2 c = p + out * (setback / 2);
      if (rng_.chance(0.5)) {
        // Paved forecourt or driveway (nuScenes labels driveways and car parks driveable).
        StaticObject paved = box_object(rng_.chance(0.5) ? kOtherFlat : kDriveable, c, yaw,
                                        frontage, setback - 0.2, 0, 0);
        paved.ground_patch = true;
        world_.objects.push_back(paved);
      } else {
        world_.objects.push_back(
            box_object(kVegetation, c, yaw, frontage * 0.9, 0.8, 0, rng_.uniform(0.6, 1.4)));
      }
    }
  }

  void garden(const Vec2& p, const Vec2& out, double yaw, double lot) {
    const int trees = rng_.range(1, 3);
    for (int t = 0; t < trees; ++t) {
      const double r = rng_.uniform(1.8, 3.6);
      const Vec2 c = p + direction(yaw) * rng_.uniform(-lot / 2 + r, lot / 2 - r) +
                     out * rng_.uniform(r + 0.5, r + 12);
      const OrientedBox fp{c, 0, r * 0.5, r * 0.5};
      if (!footprint_free(fp, 0.5)) continue;
      solids_.push_back(fp);
      const double bottom = rng_.uniform(1.5, 3.0);
      add_tree(c, r, bottom, bottom + rng_.uniform(3.5, 7.0));
    }
    const int bushes = rng_.range(0, 3);
    for (int b = 0; b < bushes; ++b) {
      const double r = rng_.uniform(0.6, 1.4);
      const Vec2 c =
          p + direction(yaw) * rng_.uniform(-lot / 2, lot / 2) + out * rng_.uniform(r + 0.3, 8);
      const OrientedBox fp{c, 0, r, r};
      if (!footprint_free(fp, 0.2)) continue;
      solids_.push_back(fp);
      world_.objects.push_back(ellipsoid(kVegetation, c, r, 0, rng_.uniform(0.8, 1.8)));
    }
  }

  void wall_or_fence(const Vec2& p, const Vec2& out, double yaw, double lot) {
    const bool wall = rng_.chance(st_.wall_chance);
    const double setback = rng_.uniform(0.4, 1.5);
    const OrientedBox fp{p + out * (setback + 0.3), yaw, lot / 2 - 0.5, 0.3};
    if (!footprint_free(fp, 0.3)) return;
    if (rng_.chance(st_.hedge_chance)) {
      // A hedge instead: a thick strip of foliage (LiDAR sees its outside, as in real frames).
      const double width = rng_.uniform(0.8, 1.6);
      OrientedBox hedge = fp;
      hedge.half_width = width / 2;
      hedge.center = p + out * (setback + width / 2);
      if (footprint_free(hedge, 0.2))
        add_solid(box_object(kVegetation, hedge.center, yaw, lot - 1.0, width, 0,
                             rng_.uniform(1.0, 2.6)));
    } else {
      add_solid(box_object(kManmade, fp.center, yaw, lot - 1.0, 0.6, 0,
                           wall ? rng_.uniform(st_.wall_lo, st_.wall_hi)
                                : rng_.uniform(st_.fence_lo, st_.fence_hi)));
    }
    if (rng_.chance(0.6)) {
      const double r = rng_.uniform(2.0, 3.4);
      const Vec2 c = p + out * (setback + 1.5 + r);
      const OrientedBox tfp{c, 0, r * 0.5, r * 0.5};
      if (footprint_free(tfp, 0.5)) {
        solids_.push_back(tfp);
        const double bottom = rng_.uniform(1.5, 3.0);
        add_tree(c, r, bottom, bottom + rng_.uniform(3.5, 6.5));
      }
    }
  }

  void plaza(const Vec2& p, const Vec2& out, double yaw, double lot) {
    const double depth = rng_.uniform(8, 18);
    const OrientedBox fp{p + out * (depth / 2 + 0.2), yaw, lot / 2 - 0.5, depth / 2};
    if (!footprint_free(fp, 0.3)) return;
    solids_.push_back(fp);
    // A paved square, or a car park (driveable surface, as nuScenes labels them).
    StaticObject paved = box_object(rng_.chance(0.5) ? kOtherFlat : kDriveable, fp.center, yaw,
                                    lot - 1.0, depth, 0, 0);
    paved.ground_patch = true;
    world_.objects.push_back(paved);
    world_.columns.push_back({fp.center, kManmade, rng_.uniform(4, 7)});
    if (rng_.chance(0.6))
      world_.objects.push_back(box_object(kOthers, fp.center + out * 2.5, yaw, 1.8, 0.6, 0, 0.8));
  }

  void construction_site(const Vec2& p, const Vec2& out, double yaw, double lot) {
    const double depth = rng_.uniform(14, 24);
    const double frontage = std::max(14.0, lot);
    const OrientedBox fp{p + out * (depth / 2 + 0.6), yaw, frontage / 2, depth / 2};
    if (!footprint_free(fp, 0.5)) return;
    solids_.push_back(fp);
    StaticObject dirt = box_object(kTerrain, fp.center, yaw, frontage, depth, 0, 0);
    dirt.ground_patch = true;
    world_.objects.push_back(dirt);
    // Site fence on all four sides, with a gate gap towards the road.
    const Vec2 f = direction(yaw);
    const double fh = rng_.uniform(1.6, 2.2);
    world_.objects.push_back(
        box_object(kManmade, fp.center + out * (depth / 2), yaw, frontage, 0.6, 0, fh));
    world_.objects.push_back(
        box_object(kManmade, fp.center + f * (frontage / 2), yaw + kPi / 2, depth, 0.6, 0, fh));
    world_.objects.push_back(
        box_object(kManmade, fp.center - f * (frontage / 2), yaw + kPi / 2, depth, 0.6, 0, fh));
    const double gate = 6;
    const double piece = (frontage - gate) / 2;
    for (int sgn : {-1, 1})
      world_.objects.push_back(
          box_object(kManmade, fp.center - out * (depth / 2) + f * (sgn * (gate + piece) / 2), yaw,
                     piece, 0.6, 0, fh));
    // Material piles (class "others") and the area left for machines.
    world_.objects.push_back(
        box_object(kOthers, fp.center + f * (frontage / 2 - 3) + out * (depth / 2 - 3), yaw,
                   rng_.uniform(2, 4), rng_.uniform(2, 3), 0, rng_.uniform(0.8, 1.6)));
    world_.sites.push_back(
        {OrientedBox{fp.center - f * 1.5, yaw, frontage / 2 - 4.0, depth / 2 - 2.0}});
  }

  // Deep block interiors: lawns with scattered trees and bushes.
  void fill_interiors() {
    const Vec2 size = region_.max - region_.min;
    const int count = int(size.x() * size.y() / 170.0 * st_.interior_density);
    for (int i = 0; i < count; ++i) {
      const Vec2 c(rng_.uniform(region_.min.x(), region_.max.x()),
                   rng_.uniform(region_.min.y(), region_.max.y()));
      const bool tree = rng_.chance(0.6);
      const double r = tree ? rng_.uniform(2.0, 4.0) : rng_.uniform(0.7, 1.5);
      const OrientedBox fp{c, 0, tree ? r * 0.5 : r, tree ? r * 0.5 : r};
      bool clear = true;
      for (const OrientedBox& o : solids_)
        if (o.overlaps(fp, tree ? 1.0 : 0.3)) {
          clear = false;
          break;
        }
      if (!clear || !field_.is_interior(c, tree ? r + 0.5 : r + 0.3)) continue;
      solids_.push_back(fp);
      if (tree) {
        const double bottom = rng_.uniform(1.2, 3.0);
        add_tree(c, r, bottom, bottom + rng_.uniform(4.0, 8.0));
      } else {
        world_.objects.push_back(ellipsoid(kVegetation, c, r, 0, rng_.uniform(0.8, 2.0)));
      }
    }
  }

  const RoadNetwork& net_;
  RoadField field_;
  Region region_;
  Rng& rng_;
  TownStyle st_;
  StaticWorld world_;
  std::vector<OrientedBox> solids_;  // buildings, walls, trees: what must not overlap
};

}  // namespace

TownStyle TownStyle::random(Rng& rng) {
  TownStyle t;
  // Lot mix: from dense downtown rows of buildings to leafy suburbs with gardens and fences.
  const double urban = rng.uniform();
  t.building_share = 0.45 + 0.35 * urban;
  t.garden_share = 0.22 - 0.14 * urban + rng.uniform(-0.04, 0.04);
  t.hedge_chance = rng.uniform(0.1, 0.6);
  t.wall_share = rng.uniform(0.06, 0.2);
  t.plaza_share = rng.uniform(0.04, 0.14);
  t.low_rise = 0.45 - 0.35 * urban;
  t.height_lo = rng.uniform(5, 9);
  t.height_hi = t.height_lo + rng.uniform(6, 24);
  t.depth_lo = rng.uniform(7, 12);
  t.depth_hi = t.depth_lo + rng.uniform(6, 16);
  t.setback_hi = rng.uniform(1.0, 7.0);
  t.gap_hi = rng.uniform(1.2, 8.0);
  t.wall_chance = rng.uniform(0.2, 0.8);
  t.wall_lo = rng.uniform(1.2, 2.0);
  t.wall_hi = t.wall_lo + rng.uniform(0.4, 1.4);
  t.fence_lo = rng.uniform(0.9, 1.4);
  t.fence_hi = t.fence_lo + rng.uniform(0.3, 1.0);
  t.street_tree_chance = rng.uniform(0.2, 0.85);
  t.tree_spacing_lo = rng.uniform(7, 12);
  t.tree_spacing_hi = t.tree_spacing_lo + rng.uniform(2, 8);
  t.crown_scale = rng.uniform(0.75, 1.3);
  t.crown_stretch = rng.uniform(0.7, 1.5);
  t.lamp_spacing_lo = rng.uniform(18, 35);
  t.lamp_spacing_hi = t.lamp_spacing_lo + rng.uniform(5, 20);
  t.interior_density = rng.uniform(0.5, 1.6);
  return t;
}

StaticWorld build_static_world(const RoadNetwork& net, const Region& region, Rng& rng,
                               const TownStyle& style) {
  return Layout(net, region, rng, style).run();
}

}  // namespace occ::gen
