#include "scenes/gen/lidar_labels.h"

#include <algorithm>
#include <cmath>

#include "scenes/classes.h"
#include "scenes/gen/rng.h"

namespace occ::gen {
namespace {

constexpr double kDeg = kPi / 180.0;
constexpr double kBin = 0.1;      // static hits are binned at 0.1 m before voxelisation
constexpr double kBoxBin = 0.05;  // agent hits, box frame
constexpr int kTileBins = 128;    // 12.8 m tiles
constexpr double kZOffset = 400;  // global heights are binned from -400 m
constexpr double kColumnTop = kColumnLayers * kLayerHeight + 0.2;

bool is_flat(uint8_t c) {
  return c >= uint8_t(OccClass::DriveableSurface) && c <= uint8_t(OccClass::Terrain);
}

struct Ray {
  Eigen::Vector3d o, d;  // origin (global) and unit direction
  uint64_t id;           // for the deterministic foliage pass-through draw
};

// Per coarse cell (kCoarse x kCoarse map cells) the highest global height any occupied layer
// reaches, so rays skip open space (over roads, lawns) a coarse cell at a time.
constexpr int kCoarse = 8;
struct CoarseTops {
  int w = 0, h = 0;
  std::vector<float> top;
  float max_top = -1e30f;
};

CoarseTops coarse_tops(const WorldMap& map) {
  CoarseTops ct;
  ct.w = (map.width() + kCoarse - 1) / kCoarse;
  ct.h = (map.height() + kCoarse - 1) / kCoarse;
  ct.top.assign(size_t(ct.w) * size_t(ct.h), -1e30f);
  for (int cy = 0; cy < map.height(); ++cy)
    for (int cx = 0; cx < map.width(); ++cx) {
      const uint8_t* col = map.column(cx, cy);
      int k = kColumnLayers - 1;
      while (k >= 0 && col[k] == kFree) --k;
      if (k < 0) continue;
      const float top = map.ground_height(cx, cy) + float(k * kLayerHeight + 0.2 + 0.01);
      float& t = ct.top[size_t(cy / kCoarse) * size_t(ct.w) + size_t(cx / kCoarse)];
      t = std::max(t, top);
      ct.max_top = std::max(ct.max_top, top);
    }
  return ct;
}

// Tests one map cell crossed over ray distances [t0, t1]: flat classes are planes at their
// layer's centre (the ground surface), everything else 0.4 m slabs. 1 = hit, 0 = go on,
// -1 = the ray ended below the ground.
int test_cell(const WorldMap& map, const Ray& ray, int cx, int cy, double t0, double t1,
              uint32_t pass_threshold, double* t_hit, uint8_t* label) {
  const double dz = ray.d.z();
  const double h = map.ground_height(cx, cy);
  const double z0 = ray.o.z() + dz * t0 - h, z1 = ray.o.z() + dz * t1 - h;
  const double lo = std::min(z0, z1), hi = std::max(z0, z1);
  if (lo > kColumnTop) return 0;
  const uint8_t* col = map.column(cx, cy);
  double best = 1e30;
  uint8_t best_label = kFree;
  // The ground surface: the lowest flat layer (0, or 1 for a raised sidewalk).
  for (int k = 0; k < 2; ++k) {
    if (!is_flat(col[k])) continue;
    const double s = k * kLayerHeight;
    if (lo <= s) {
      const double t = z0 <= s ? t0 : t0 + (s - z0) / dz;
      if (t < best) best = t, best_label = col[k];
    }
    break;
  }
  const int k0 = std::max(0, int(std::floor((lo + 0.2) / kLayerHeight)));
  const int k1 = std::min(kColumnLayers - 1, int(std::floor((hi + 0.2) / kLayerHeight)));
  for (int k = k0; k <= k1; ++k) {
    const uint8_t cls = col[k];
    if (cls == kFree || is_flat(cls)) continue;
    if (cls == uint8_t(OccClass::Vegetation) && pass_threshold) {
      uint64_t s = ray.id ^ (uint64_t(cx) << 40) ^ (uint64_t(cy) << 20) ^ uint64_t(k);
      if (uint32_t(splitmix64(s) >> 32) < pass_threshold) continue;
    }
    const double bottom = k * kLayerHeight - 0.2, top = bottom + kLayerHeight;
    double t = t0;
    if (z0 > top)
      t = t0 + (top - z0) / dz;
    else if (z0 < bottom)
      t = t0 + (bottom - z0) / dz;
    if (t < best) best = t, best_label = cls;
  }
  if (best_label != kFree) {
    *t_hit = std::clamp(best, t0, t1);
    *label = best_label;
    return 1;
  }
  return hi < -1.0 ? -1 : 0;
}

// Ray distance to the next cell boundary along one axis (cells of `size` from `origin`).
struct Axis {
  int cell, step;
  double t_next, t_delta;
  Axis(double o, double d, double origin, double size, double t) {
    const double p = o + d * t;
    cell = int(std::floor((p - origin) / size));
    step = d > 0 ? 1 : -1;
    if (std::abs(d) < 1e-12) {
      t_next = t_delta = 1e30;
      return;
    }
    t_delta = size / std::abs(d);
    t_next = (origin + (cell + (d > 0 ? 1 : 0)) * size - o) / d;
    if (t_next < t) t_next = t;  // rounding at a boundary
  }
};

// Where a ray first meets the static town (the 2.5D map): a 2D DDA over coarse cells, and over
// the map cells of those the ray passes low enough to meet something.
bool cast_static(const WorldMap& map, const CoarseTops& ct, const Ray& ray, double max_range,
                 uint32_t pass_threshold, double* t_hit, uint8_t* label) {
  const double c = map.cell(), cc = c * kCoarse;
  const Vec2 rmin = map.region().min;
  const double dx = ray.d.x(), dy = ray.d.y(), dz = ray.d.z();
  Axis ax(ray.o.x(), dx, rmin.x(), cc, 0), ay(ray.o.y(), dy, rmin.y(), cc, 0);
  double t0 = 0;
  for (;;) {
    if (ax.cell < 0 || ay.cell < 0 || ax.cell >= ct.w || ay.cell >= ct.h) return false;
    const double t1 = std::min({ax.t_next, ay.t_next, max_range});
    const double zlo = ray.o.z() + dz * (dz < 0 ? t1 : t0);
    if (dz >= 0 && zlo > ct.max_top) return false;
    if (zlo <= ct.top[size_t(ay.cell) * size_t(ct.w) + size_t(ax.cell)]) {
      // Fine walk inside this coarse cell.
      const double tm = t0 + 1e-9;
      Axis fx(ray.o.x(), dx, rmin.x(), c, tm), fy(ray.o.y(), dy, rmin.y(), c, tm);
      const int x0 = ax.cell * kCoarse, y0 = ay.cell * kCoarse;
      fx.cell = std::clamp(fx.cell, x0, std::min(map.width() - 1, x0 + kCoarse - 1));
      fy.cell = std::clamp(fy.cell, y0, std::min(map.height() - 1, y0 + kCoarse - 1));
      double f0 = t0;
      for (;;) {
        const double f1 = std::min({fx.t_next, fy.t_next, t1});
        const int r = test_cell(map, ray, fx.cell, fy.cell, f0, f1, pass_threshold, t_hit, label);
        if (r != 0) return r > 0;
        if (f1 >= t1) break;
        f0 = f1;
        if (fx.t_next < fy.t_next) {
          fx.cell += fx.step;
          fx.t_next += fx.t_delta;
        } else {
          fy.cell += fy.step;
          fy.t_next += fy.t_delta;
        }
        if (fx.cell < x0 || fy.cell < y0 || fx.cell >= std::min(map.width(), x0 + kCoarse) ||
            fy.cell >= std::min(map.height(), y0 + kCoarse))
          break;
      }
    }
    if (t1 >= max_range) return false;
    t0 = t1;
    if (ax.t_next < ay.t_next) {
      ax.cell += ax.step;
      ax.t_next += ax.t_delta;
    } else {
      ay.cell += ay.step;
      ay.t_next += ay.t_delta;
    }
  }
}

// An agent box at one sweep, with what the per-ray test needs.
struct SweepBox {
  int track;
  Vec2 center;
  double cos_yaw, sin_yaw, base, half_length, half_width, height;
  Vec2 bearing;     // unit vector from the sensor to the centre
  double cos_half;  // rays within this angle of `bearing` may hit (azimuth cull)
};

// Slab test in the box frame; returns the entry distance or a negative value.
double hit_box(const SweepBox& b, const Ray& r, Eigen::Vector3d* local) {
  const Vec2 d0(r.o.x() - b.center.x(), r.o.y() - b.center.y());
  const double o[3] = {b.cos_yaw * d0.x() + b.sin_yaw * d0.y(),
                       -b.sin_yaw * d0.x() + b.cos_yaw * d0.y(), r.o.z() - b.base};
  const double d[3] = {b.cos_yaw * r.d.x() + b.sin_yaw * r.d.y(),
                       -b.sin_yaw * r.d.x() + b.cos_yaw * r.d.y(), r.d.z()};
  const double lo[3] = {-b.half_length, -b.half_width, 0},
               hi[3] = {b.half_length, b.half_width, b.height};
  double tn = 0, tf = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return -1;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    tn = std::max(tn, ta);
    tf = std::min(tf, tb);
    if (tn > tf) return -1;
  }
  *local = Eigen::Vector3d(o[0] + d[0] * tn, o[1] + d[1] * tn, o[2] + d[2] * tn);
  return tn;
}

EgoPose2 lerp_pose(const EgoPose2& a, const EgoPose2& b, double w) {
  EgoPose2 p = a;
  p.pos = a.pos + (b.pos - a.pos) * w;
  p.yaw = a.yaw + wrap_angle(b.yaw - a.yaw) * w;
  p.ground = a.ground + (b.ground - a.ground) * w;
  return p;
}

// Majority label per key among sorted (key << 8 | label) codes; ties go to the lower label.
template <typename Fn>
void for_each_majority(const std::vector<uint64_t>& codes, Fn&& fn) {
  size_t i = 0;
  while (i < codes.size()) {
    const uint64_t key = codes[i] >> 8;
    uint8_t best = 0;
    size_t best_n = 0;
    while (i < codes.size() && (codes[i] >> 8) == key) {
      const uint8_t l = uint8_t(codes[i] & 0xff);
      size_t n = 0;
      while (i < codes.size() && codes[i] == ((key << 8) | l)) ++i, ++n;
      if (n > best_n) best = l, best_n = n;
    }
    fn(key, best);
  }
}

}  // namespace

HitCloud accumulate_hits(const WorldMap& map, const TrafficResult& traffic,
                         const std::vector<EgoPose2>& ego, const SweepLidarOptions& opt) {
  HitCloud out;
  out.agents.resize(traffic.agents.size());
  if (ego.empty()) return out;
  const Vec2 rmin = map.region().min;
  const int bins_x = int(std::ceil((map.region().max.x() - rmin.x()) / kBin)) + 1;
  const int bins_y = int(std::ceil((map.region().max.y() - rmin.y()) / kBin)) + 1;
  out.tile_origin = rmin;
  out.tile_size = kTileBins * kBin;
  out.tiles_x = (bins_x + kTileBins - 1) / kTileBins;
  out.tiles_y = (bins_y + kTileBins - 1) / kTileBins;

  std::vector<uint64_t> static_codes;
  std::vector<std::vector<uint64_t>> box_codes(traffic.agents.size());

  // Beams, and per beam the azimuth stride: interleave, times the thinning of steep beams.
  struct Beam {
    double cos_el, sin_el;
    int stride;
  };
  std::vector<Beam> beams;
  for (int b = 0; b < opt.beams; ++b) {
    const double el = (opt.min_elevation_deg + (opt.max_elevation_deg - opt.min_elevation_deg) * b /
                                                   std::max(1, opt.beams - 1)) *
                      kDeg;
    int thin = 1;
    if (el < -0.02) {
      const double ground_range = opt.mount_height / std::tan(-el);
      const double spacing = 2 * kPi * ground_range / opt.azimuth_steps;
      thin = std::max(1, int(opt.ground_spacing / spacing));
    }
    beams.push_back({std::cos(el), std::sin(el), std::max(1, opt.interleave) * thin});
  }
  const CoarseTops tops = coarse_tops(map);
  const uint32_t pass_threshold =
      uint32_t(std::clamp(opt.vegetation_pass, 0.0, 1.0) * 4294967295.0);

  const int frames = int(ego.size());
  const int per_frame = std::max(1, int(std::lround(opt.sweep_hz * kStepSeconds)));
  const int sweeps = (frames - 1) * per_frame + 1;
  std::vector<SweepBox> boxes;
  for (int n = 0; n < sweeps; ++n) {
    const int f = std::min(frames - 1, n / per_frame);
    const double w = f + 1 < frames ? double(n - f * per_frame) / per_frame : 0.0;
    const EgoPose2 pose = lerp_pose(ego[size_t(f)], ego[size_t(std::min(frames - 1, f + 1))], w);
    const Vec2 sensor_xy = pose.pos + direction(pose.yaw) * opt.mount_forward;
    const Eigen::Vector3d sensor(sensor_xy.x(), sensor_xy.y(), pose.ground + opt.mount_height);

    boxes.clear();
    for (size_t a = 0; a < traffic.agents.size(); ++a) {
      const AgentTrack& t = traffic.agents[a];
      const AgentSample& s0 = t.samples[size_t(f)];
      const AgentSample& s1 = t.samples[size_t(std::min(frames - 1, f + 1))];
      const Vec2 c = s0.pos + (s1.pos - s0.pos) * w;
      const Vec2 rel = c - sensor_xy;
      const double dist = rel.norm();
      const double radius = std::hypot(t.size.x(), t.size.y()) / 2;
      if (dist - radius > opt.max_range) continue;
      const double yaw = s0.yaw + wrap_angle(s1.yaw - s0.yaw) * w;
      SweepBox b;
      b.track = int(a);
      b.center = c;
      b.cos_yaw = std::cos(yaw);
      b.sin_yaw = std::sin(yaw);
      b.base = map.height_at(c);
      b.half_length = t.size.x() / 2;
      b.half_width = t.size.y() / 2;
      b.height = t.size.z();
      b.bearing = dist > 1e-6 ? Vec2(rel / dist) : Vec2(1, 0);
      b.cos_half =
          dist <= radius + 0.01 ? -2.0 : std::cos(std::asin(std::min(1.0, radius / dist)) + 0.01);
      boxes.push_back(b);
    }

    for (size_t bi = 0; bi < beams.size(); ++bi) {
      const Beam& beam = beams[bi];
      for (int a = n % beam.stride; a < opt.azimuth_steps; a += beam.stride) {
        const double az = pose.yaw + 2 * kPi * a / opt.azimuth_steps;
        const Vec2 hz(std::cos(az), std::sin(az));
        Ray ray{sensor, Eigen::Vector3d(beam.cos_el * hz.x(), beam.cos_el * hz.y(), beam.sin_el),
                mix_seed(uint64_t(n), uint64_t(bi) * 4096 + uint64_t(a))};
        ++out.rays;
        double t_static = opt.max_range;
        uint8_t label = kFree;
        const bool hit_static =
            cast_static(map, tops, ray, opt.max_range, pass_threshold, &t_static, &label);
        double t_best = hit_static ? t_static : opt.max_range;
        int best_box = -1;
        Eigen::Vector3d local, best_local;
        for (size_t k = 0; k < boxes.size(); ++k) {
          if (hz.dot(boxes[k].bearing) < boxes[k].cos_half) continue;
          const double t = hit_box(boxes[k], ray, &local);
          if (t >= 0 && t < t_best) t_best = t, best_box = int(k), best_local = local;
        }
        if (best_box >= 0) {
          const SweepBox& b = boxes[size_t(best_box)];
          const AgentTrack& t = traffic.agents[size_t(b.track)];
          auto bin = [](double v) {
            return uint64_t(std::clamp(int(std::floor((v + 25.0) / kBoxBin)), 0, 1023));
          };
          box_codes[size_t(b.track)].push_back(
              ((bin(best_local.x()) << 20 | bin(best_local.y()) << 10 | bin(best_local.z())) << 8) |
              category_occ_class(t.category));
        } else if (hit_static) {
          const Eigen::Vector3d p = ray.o + ray.d * t_static;
          const int ix = int(std::floor((p.x() - rmin.x()) / kBin)),
                    iy = int(std::floor((p.y() - rmin.y()) / kBin));
          const int iz = int(std::floor((p.z() + kZOffset) / kBin));
          if (ix < 0 || iy < 0 || ix >= bins_x || iy >= bins_y || iz < 0 || iz >= 8192) continue;
          const uint64_t tile =
              uint64_t(iy / kTileBins) * uint64_t(out.tiles_x) + uint64_t(ix / kTileBins);
          const uint64_t key =
              (((tile << 7 | uint64_t(iy % kTileBins)) << 7 | uint64_t(ix % kTileBins)) << 13) |
              uint64_t(iz);
          static_codes.push_back(key << 8 | label);
        }
      }
    }
  }

  // Bins with their majority label, statics grouped by tile.
  std::sort(static_codes.begin(), static_codes.end());
  out.tile_begin.assign(size_t(out.tiles_x) * size_t(out.tiles_y) + 1, 0);
  for_each_majority(static_codes, [&](uint64_t key, uint8_t label) {
    const int iz = int(key & 8191), ixl = int((key >> 13) & 127), iyl = int((key >> 20) & 127);
    const uint64_t tile = key >> 27;
    const int ix = int(tile % uint64_t(out.tiles_x)) * kTileBins + ixl;
    const int iy = int(tile / uint64_t(out.tiles_x)) * kTileBins + iyl;
    out.statics.push_back({float(rmin.x() + (ix + 0.5) * kBin), float(rmin.y() + (iy + 0.5) * kBin),
                           float((iz + 0.5) * kBin - kZOffset), label});
    ++out.tile_begin[size_t(tile) + 1];
  });
  for (size_t t = 1; t < out.tile_begin.size(); ++t) out.tile_begin[t] += out.tile_begin[t - 1];
  for (size_t a = 0; a < box_codes.size(); ++a) {
    std::sort(box_codes[a].begin(), box_codes[a].end());
    for_each_majority(box_codes[a], [&](uint64_t key, uint8_t label) {
      auto unbin = [](uint64_t b) { return float((double(b) + 0.5) * kBoxBin - 25.0); };
      out.agents[a].push_back(
          {unbin((key >> 20) & 1023), unbin((key >> 10) & 1023), unbin(key & 1023), label});
    });
  }
  return out;
}

OccupancyGrid voxelise_hits(const HitCloud& hits, const std::vector<SolidBox>& boxes,
                            const EgoPose2& ego, const GridSpec& spec) {
  OccupancyGrid grid = OccupancyGrid::empty(spec);
  // Per voxel a running majority vote (Boyer-Moore): deterministic for a fixed hit order.
  std::vector<uint16_t> votes(spec.count(), 0);
  uint8_t* sem = grid.semantics.data();
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  const float inv = 1.0f / spec.voxel_size;
  auto vote = [&](double gx, double gy, double gz, uint8_t label) {
    const double dx = gx - ego.pos.x(), dy = gy - ego.pos.y();
    const float x = float(c * dx + s * dy), y = float(-s * dx + c * dy),
                z = float(ego.to_ego_z(gz));
    const int i = int(std::floor((x - spec.origin.x()) * inv)),
              j = int(std::floor((y - spec.origin.y()) * inv));
    const int k = int(std::floor((z - spec.origin.z()) * inv));
    if (i < 0 || j < 0 || k < 0 || i >= spec.nx || j >= spec.ny || k >= spec.nz) return;
    const size_t at = spec.index(i, j, k);
    uint16_t& n = votes[at];
    if (sem[at] == kFree || n == 0) {
      sem[at] = label;
      n = 1;
    } else if (sem[at] == label) {
      n = uint16_t(std::min(65535, n + 1));
    } else {
      --n;
    }
  };

  // Statics: the tiles overlapping the grid's circumscribed square.
  const double reach =
      std::hypot(std::max(std::abs(spec.origin.x()), std::abs(spec.max_corner().x())),
                 std::max(std::abs(spec.origin.y()), std::abs(spec.max_corner().y())));
  const int tx0 =
      std::max(0, int(std::floor((ego.pos.x() - reach - hits.tile_origin.x()) / hits.tile_size)));
  const int tx1 =
      std::min(hits.tiles_x - 1,
               int(std::floor((ego.pos.x() + reach - hits.tile_origin.x()) / hits.tile_size)));
  const int ty0 =
      std::max(0, int(std::floor((ego.pos.y() - reach - hits.tile_origin.y()) / hits.tile_size)));
  const int ty1 =
      std::min(hits.tiles_y - 1,
               int(std::floor((ego.pos.y() + reach - hits.tile_origin.y()) / hits.tile_size)));
  for (int ty = ty0; ty <= ty1; ++ty)
    for (int tx = tx0; tx <= tx1; ++tx) {
      const size_t t = size_t(ty) * size_t(hits.tiles_x) + size_t(tx);
      for (uint32_t p = hits.tile_begin[t]; p < hits.tile_begin[t + 1]; ++p) {
        const HitCloud::Point& h = hits.statics[p];
        vote(h.x, h.y, h.z, h.label);
      }
    }

  // Agents: each one's box-frame hits placed at its keyframe pose.
  for (size_t a = 0; a < boxes.size() && a < hits.agents.size(); ++a) {
    const SolidBox& b = boxes[a];
    const Vec2 rel = b.footprint.center - ego.pos;
    if (rel.norm() > reach + b.footprint.bounding_radius()) continue;
    const double cb = std::cos(b.footprint.yaw), sb = std::sin(b.footprint.yaw);
    for (const HitCloud::BoxPoint& p : hits.agents[a])
      vote(b.footprint.center.x() + cb * p.u - sb * p.v,
           b.footprint.center.y() + sb * p.u + cb * p.v, b.base + p.w, p.label);
  }
  return grid;
}

}  // namespace occ::gen
