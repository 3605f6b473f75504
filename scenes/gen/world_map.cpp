#include "scenes/gen/world_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scenes/classes.h"

namespace occ::gen {

WorldMap::WorldMap(const Region& region, double cell, const Terrain& terrain)
    : region_(region), cell_(cell), inv_cell_(1.0 / cell), terrain_(terrain) {
  w_ = int(std::ceil((region.max.x() - region.min.x()) * inv_cell_));
  h_ = int(std::ceil((region.max.y() - region.min.y()) * inv_cell_));
  columns_.assign(size_t(w_) * size_t(h_) * kColumnLayers, kFree);
  ground_.assign(size_t(w_) * size_t(h_), uint8_t(OccClass::Terrain));
  height_.assign(size_t(w_) * size_t(h_), 0.0f);
  std::memset(outside_, kFree, sizeof(outside_));
  outside_[0] = uint8_t(OccClass::Terrain);
}

uint8_t WorldMap::ground_at(const Vec2& p) const {
  const int cx = int(std::floor((p.x() - region_.min.x()) * inv_cell_));
  const int cy = int(std::floor((p.y() - region_.min.y()) * inv_cell_));
  if (cx < 0 || cy < 0 || cx >= w_ || cy >= h_) return uint8_t(OccClass::Terrain);
  return ground_[size_t(cy) * size_t(w_) + size_t(cx)];
}

namespace {

struct BestTwo {
  float v1 = 1e9f, v2 = 1e9f;
  int32_t e1 = -1, e2 = -1;
  float s1 = 0, lat1 = 0;  // arc length along and distance from the nearest road's centre line

  void add(float v, int32_t e, float s, float lat) {
    if (e == e1) {
      if (v < v1) v1 = v, s1 = s, lat1 = lat;
      return;
    }
    if (e == e2) {
      if (v < v2) v2 = v;
      if (v2 < v1) std::swap(v1, v2), std::swap(e1, e2), s1 = s, lat1 = lat;
      return;
    }
    if (v < v1) {
      v2 = v1, e2 = e1;
      v1 = v, e1 = e, s1 = s, lat1 = lat;
    } else if (v < v2) {
      v2 = v, e2 = e;
    }
  }
};

// Iterates the map cells whose centres fall inside an oriented box grown by `grow`.
template <typename Fn>
void for_cells_in_box(WorldMap& map, const OrientedBox& box, double grow, Fn&& fn) {
  const double r = box.bounding_radius() + grow;
  const Region& reg = map.region();
  const int x0 = std::max(0, int((box.center.x() - r - reg.min.x()) / map.cell()));
  const int x1 = std::min(map.width() - 1, int((box.center.x() + r - reg.min.x()) / map.cell()));
  const int y0 = std::max(0, int((box.center.y() - r - reg.min.y()) / map.cell()));
  const int y1 = std::min(map.height() - 1, int((box.center.y() + r - reg.min.y()) / map.cell()));
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  for (int cy = y0; cy <= y1; ++cy)
    for (int cx = x0; cx <= x1; ++cx) {
      const Vec2 d = map.cell_center(cx, cy) - box.center;
      const double u = d.x() * c + d.y() * s, v = -d.x() * s + d.y() * c;
      if (std::abs(u) <= box.half_length + grow && std::abs(v) <= box.half_width + grow)
        fn(cx, cy, u, v);
    }
}

void fill_layers(uint8_t* col, uint8_t cls, double z0, double z1) {
  for (int k = first_layer(z0); k <= last_layer(z1); ++k) col[k] = cls;
}

}  // namespace

WorldMap rasterise_world(const RoadNetwork& net, const StaticWorld& world, const Region& region,
                         const Terrain& terrain, double cell) {
  WorldMap map(region, cell, terrain);
  const int w = map.width(), h = map.height();
  RoadField field(net);

  // Step 1: per cell, the two nearest roads (distance beyond each road's half width).
  std::vector<BestTwo> best(size_t(w) * size_t(h));
  for (size_t ei = 0; ei < net.edges.size(); ++ei) {
    const RoadEdge& e = net.edges[ei];
    const double hw = e.half_width();
    const double reach = hw + e.sidewalk + RoadField::kFillet + 1.0;
    const auto& pts = e.center.points();
    const auto& cum = e.center.cumulative();
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      const Vec2 a = pts[i], b = pts[i + 1];
      const Vec2 lo = a.cwiseMin(b) - Vec2(reach, reach), hi = a.cwiseMax(b) + Vec2(reach, reach);
      const int x0 = std::max(0, int((lo.x() - region.min.x()) / cell));
      const int x1 = std::min(w - 1, int((hi.x() - region.min.x()) / cell));
      const int y0 = std::max(0, int((lo.y() - region.min.y()) / cell));
      const int y1 = std::min(h - 1, int((hi.y() - region.min.y()) / cell));
      const double seg = cum[i + 1] - cum[i];
      for (int cy = y0; cy <= y1; ++cy)
        for (int cx = x0; cx <= x1; ++cx) {
          double t;
          const double d = distance_to_segment(map.cell_center(cx, cy), a, b, &t);
          if (d > reach) continue;
          best[size_t(cy) * size_t(w) + size_t(cx)].add(float(d - hw), int32_t(ei),
                                                        float(cum[i] + t * seg), float(d));
        }
    }
  }

  // Step 2: ground classes. Sidewalks are raised: their far part also fills layer 1.
  constexpr uint8_t kRoad = uint8_t(OccClass::DriveableSurface);
  constexpr uint8_t kSidewalk = uint8_t(OccClass::Sidewalk);
  constexpr uint8_t kOtherFlat = uint8_t(OccClass::OtherFlat);
  constexpr uint8_t kTerrain = uint8_t(OccClass::Terrain);
  for (int cy = 0; cy < h; ++cy)
    for (int cx = 0; cx < w; ++cx) {
      const BestTwo& b = best[size_t(cy) * size_t(w) + size_t(cx)];
      uint8_t* col = map.column(cx, cy);
      uint8_t g = kTerrain;
      const Vec2 p = map.cell_center(cx, cy);
      double height = terrain.base_at(p);
      double verge = 1;  // share of the verge relief at this cell (0 on roads and sidewalks)
      if (b.e1 >= 0) {
        const RoadEdge& e = net.edges[size_t(b.e1)];
        const double f = field.combine(b.v1, b.e1, b.v2, b.e2);
        const double beyond = (f - e.sidewalk) / terrain.verge_ramp();
        verge = beyond <= 0 ? 0 : beyond >= 1 ? 1 : beyond * beyond * (3 - 2 * beyond);
        if (f < 0) {
          const double across = e.half_width() > 0 ? b.lat1 / e.half_width() : 1;
          height += terrain.crown() * std::max(0.0, 1 - across * across);
          const bool median = e.median > 0 && b.lat1 < e.median / 2 && b.s1 > e.stop_a + 1 &&
                              b.s1 < e.center.length() - e.stop_b - 1;
          g = median ? kOtherFlat : kRoad;
        } else if (f < e.sidewalk || (b.e2 >= 0 && b.v2 < net.edges[size_t(b.e2)].sidewalk)) {
          // The union of both nearest roads' sidewalk bands: where a wide and a narrow sidewalk
          // meet at a corner, the wider one wins (no lawn notch in the corner).
          g = kSidewalk;
          // Raised past the curb: the surface is in layer 1 (as in the real sample, where 56 %
          // of sidewalk voxels are in layer 1); the layer below is hidden, so it stays free.
          if (f > 0.8) col[1] = kSidewalk;
        }
      }
      col[0] = g == kSidewalk && col[1] == kSidewalk ? kFree : g;
      map.ground(cx, cy) = g;
      map.ground_height(cx, cy) = float(height + verge * terrain.verge_at(p));
    }

  // Step 3: ground patches (plazas, site dirt) over interior ground only.
  for (const StaticObject& o : world.objects) {
    if (!o.ground_patch) continue;
    for_cells_in_box(map, o.footprint, 0, [&](int cx, int cy, double, double) {
      uint8_t& g = map.ground(cx, cy);
      if (g == kRoad || g == kSidewalk) return;
      g = o.occ_class;
      map.column(cx, cy)[0] = o.occ_class;
    });
  }

  // Step 4: solid objects. Buildings are shells: 0.6 m walls and a roof when below the grid top.
  for (const StaticObject& o : world.objects) {
    if (o.ground_patch) continue;
    if (o.shape == StaticObject::Shape::Ellipsoid) {
      const double r = o.footprint.half_length;
      const double zc = (o.z0 + o.z1) / 2, hz = (o.z1 - o.z0) / 2;
      for_cells_in_box(map, OrientedBox{o.footprint.center, 0, r, r}, 0,
                       [&](int cx, int cy, double u, double v) {
                         const double rho2 = (u * u + v * v) / (r * r);
                         if (rho2 > 1) return;
                         const double half = hz * std::sqrt(1 - rho2);
                         fill_layers(map.column(cx, cy), o.occ_class, zc - half, zc + half);
                       });
      continue;
    }
    for_cells_in_box(map, o.footprint, 0, [&](int cx, int cy, double u, double v) {
      uint8_t* col = map.column(cx, cy);
      if (!o.hollow) {
        fill_layers(col, o.occ_class, o.z0, o.z1);
        return;
      }
      const double edge =
          std::min(o.footprint.half_length - std::abs(u), o.footprint.half_width - std::abs(v));
      if (edge < 0.6) {
        fill_layers(col, o.occ_class, 0, o.z1);
        map.ground(cx, cy) = kGroundBuilding;
      } else {
        std::memset(col, kFree, kColumnLayers);
        if (o.z1 / kLayerHeight < kColumnLayers) fill_layers(col, o.occ_class, o.z1 - 0.3, o.z1);
        map.ground(cx, cy) = kGroundBuilding;
      }
    });
  }
  return map;
}

void paint_columns(WorldMap& map, const std::vector<ThinColumn>& columns) {
  const Region& reg = map.region();
  for (const ThinColumn& tc : columns) {
    const int cx0 = int(std::floor((tc.pos.x() - 0.2 - reg.min.x()) / map.cell() + 0.5));
    const int cy0 = int(std::floor((tc.pos.y() - 0.2 - reg.min.y()) / map.cell() + 0.5));
    const int n = std::max(1, int(std::lround(0.4 / map.cell())));
    for (int cy = cy0; cy < cy0 + n; ++cy)
      for (int cx = cx0; cx < cx0 + n; ++cx) {
        if (cx < 0 || cy < 0 || cx >= map.width() || cy >= map.height()) continue;
        fill_layers(map.column(cx, cy), tc.occ_class, 0, tc.z1);
      }
  }
}

}  // namespace occ::gen
