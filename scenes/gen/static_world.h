// Static objects of the town beside the roads: buildings, walls, fences, trees, bushes, poles,
// paved plazas, street furniture and construction sites. Placed lot by lot along the roads of a
// region, never on a road or sidewalk lane that agents use. Global map frame, heights in metres
// above the ground.
#pragma once

#include <cstdint>
#include <vector>

#include "scenes/gen/geometry.h"
#include "scenes/gen/rng.h"
#include "scenes/gen/road_network.h"

namespace occ::gen {

struct StaticObject {
  enum class Shape { Box, Ellipsoid };
  Shape shape = Shape::Box;
  uint8_t occ_class = 15;     // Occ3D class id
  OrientedBox footprint;      // ellipsoids: centre and horizontal radius = half_length
  double z0 = 0, z1 = 1;      // height range above the ground
  bool hollow = false;        // buildings: walls and roof only (Occ3D sees surfaces, not interiors)
  bool ground_patch = false;  // replaces the ground class (plazas, lawns, site dirt) instead
};

// A thin vertical column (pole, tree trunk) drawn per frame into the voxel column containing it,
// so it never disappears between map cells.
struct ThinColumn {
  Vec2 pos;
  uint8_t occ_class = 15;
  double z1 = 5;  // top above the ground
};

// Space inside a fenced construction site for the agent spawner (construction vehicles, cones).
struct SiteArea {
  OrientedBox area;
};

struct StaticWorld {
  std::vector<StaticObject> objects;
  std::vector<ThinColumn> columns;
  std::vector<OrientedBox> sidewalk_obstacles;  // footprints agents must not be spawned on
  std::vector<SiteArea> sites;
};

// Axis-aligned region of the map.
struct Region {
  Vec2 min = Vec2::Zero(), max = Vec2::Zero();
  bool contains(const Vec2& p, double margin = 0) const {
    return p.x() >= min.x() - margin && p.y() >= min.y() - margin && p.x() <= max.x() + margin &&
           p.y() <= max.y() + margin;
  }
};

// Signed distance from a point to the road surface's edge (negative on the road), the union of
// all roads with curb fillets where two roads meet at an angle; and the nearest road. Shared by
// the layout and the rasteriser so both agree on where the road ends.
struct RoadFieldValue {
  double value = 1e9;         // combined field
  int edge = -1;              // nearest road
  double v1 = 1e9, v2 = 1e9;  // per-road distances beyond the half width, nearest two roads
  int e1 = -1, e2 = -1;
};
class RoadField {
 public:
  static constexpr double kFillet = 5.0;  // smooth-union width, metres (curb radius ~ this)
  explicit RoadField(const RoadNetwork& net);
  RoadFieldValue at(const Vec2& p) const;
  // Merges the two smallest per-road distances (from different roads).
  double combine(double v1, int e1, double v2, int e2) const;
  // Whether p lies beyond the sidewalk of its nearest road by at least `margin` metres.
  bool is_interior(const Vec2& p, double margin = 0) const;

 private:
  const RoadNetwork& net_;
  std::vector<Vec2> box_min_, box_max_;           // per edge, grown by its reach
  std::vector<std::vector<int>> straight_pairs_;  // per edge: edges continuing it straight
};

// How a town looks, drawn once per scene so that towns differ: the mix of lots, building
// heights, depths, setbacks and gaps (facades), walls and fences, street trees and crown shapes,
// lamp spacing and the density of block-interior vegetation. The defaults are the original town.
struct TownStyle {
  double building_share = 0.55, garden_share = 0.17, wall_share = 0.12,
         plaza_share = 0.11;             // rest: sites
  double low_rise = 0.2;                 // share of 3-4.5 m buildings
  double height_lo = 6, height_hi = 30;  // the others
  double depth_lo = 9, depth_hi = 24, setback_hi = 5.0, gap_hi = 4.0;
  double wall_chance = 0.5;   // wall (vs fence) on a wall-or-fence lot
  double hedge_chance = 0.0;  // a hedge instead of either
  double wall_lo = 1.6, wall_hi = 2.8, fence_lo = 1.1, fence_hi = 2.0;
  double street_tree_chance = 0.5, tree_spacing_lo = 9, tree_spacing_hi = 14;
  double crown_scale = 1.0;    // crown radii
  double crown_stretch = 1.0;  // crown heights (tall narrow vs flat wide crowns)
  double lamp_spacing_lo = 25, lamp_spacing_hi = 40;
  double interior_density = 1.0;  // trees and bushes in block interiors

  static TownStyle random(Rng& rng);
};

StaticWorld build_static_world(const RoadNetwork& net, const Region& region, Rng& rng,
                               const TownStyle& style = {});

}  // namespace occ::gen
