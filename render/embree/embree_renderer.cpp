// Embree backend: primary and shadow rays in coherent 8-ray packets over 4x2 pixel blocks, AO
// rays in packets of one pixel's samples, blocks handed out to one worker per core through an
// atomic counter. Lane data is kept as structure-of-arrays (one float[8] per quantity) so the
// per-lane set-up and shading stay short, branch-light loops.
#include <embree3/rtcore.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>
#include <vector>

#include "render/backend_factories.h"
#include "render/bev.h"
#include "render/embree/embree_handles.h"
#include "render/embree/embree_sampling.h"
#include "render/embree/embree_scene.h"
#include "render/scene_geometry.h"
#include "render/shading.h"
#include "scenes/error.h"

namespace occ {
namespace {

using embree::AoSample;
using embree::fast_floor;
using embree::GeomId;
using embree::kPi;
// 8-ray packets over 4x2 pixel blocks: 8 is the native width on AVX2 (no AVX-512 here), where
// Embree runs 16-wide packets as two halves (~13 % slower on primary rays, measured).
constexpr int kLanes = 8;
constexpr int kBlockW = 4, kBlockH = 2;
constexpr float kInf = std::numeric_limits<float>::infinity();

// Everything one frame needs, shared read-only by the workers.
struct Frame {
  Frame(const RenderScene& s, const SceneGeometry& g, RTCScene solid_scene,
        const embree::OverlayScene& o, const Camera& c)
      : scene(s), geom(g), solid(solid_scene), overlay(o), cam(c) {}
  const RenderScene& scene;
  const SceneGeometry& geom;
  RTCScene solid;                       // voxels + ego: every ray
  const embree::OverlayScene& overlay;  // tubes + markers: rays crossing overlay.lower/upper
  const Camera& cam;
  LightRig rig;
  int ss = 1;
  bool shadows = true, ao = false, edges = true;
  int ao_samples = 0;
  float ao_radius = 1.0f;
  std::vector<AoSample> ao_pattern;
  std::vector<Eigen::Vector3f> sun_dirs;  // per subsample (jittered over the sun disk)
  float pixel_angle = 0.0f;               // radians per pixel (perspective), metres (ortho)
  // Primary rays are affine in the pixel position: origin/direction = base + px * dx + py * dy
  // (perspective: the origin is the eye and dot(direction, forward) = 1, so the hit distance t
  // is the view depth; ortho: the direction is forward and the origin moves).
  Eigen::Vector3f ray_base, ray_dx, ray_dy;
  Eigen::Vector3f eye, fwd;
  bool ortho = false;
  float tnear = 0.0f, tfar = 1000.0f;
  bool ground = false;
  float floor_z = 0.0f;
  float voxel_size = 0.4f;
  Eigen::Vector3f grid_origin;
  RenderOutput* out = nullptr;
  bool transparent = false, solid_background = false;
  Eigen::Vector3f ground_albedo;
  Eigen::Vector3f solid_bg;
  bool haze = false;
  embree::HazeTable haze_table;
};

// Whether the segment o + t d, t in [t0, t1], crosses the box [lo, hi] (slab test).
inline bool crosses_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const float o[3],
                        const float d[3], float t0, float t1) {
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0f) {  // parallel to the slab: inside iff the origin is
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Lanes of a traced packet whose ray (up to its current tfar) may meet the overlay.
template <typename Ray8>
bool overlay_lanes(const Frame& f, const Ray8& r, const int* valid, int* out) {
  bool any = false;
  for (int l = 0; l < kLanes; ++l) {
    const float o[3] = {r.org_x[l], r.org_y[l], r.org_z[l]};
    const float d[3] = {r.dir_x[l], r.dir_y[l], r.dir_z[l]};
    bool cross = valid[l] && r.tfar[l] >= r.tnear[l];
    if (cross) {
      // Cheap reject first: the box around the segment's end points misses the overlay (most
      // primary and AO rays, whose segments are short or end on the ground).
      const float t1 = std::min(r.tfar[l], 1e4f);
      for (int a = 0; a < 3 && cross; ++a) {
        const float e0 = o[a] + r.tnear[l] * d[a], e1 = o[a] + t1 * d[a];
        cross = std::max(e0, e1) >= f.overlay.lower[a] && std::min(e0, e1) <= f.overlay.upper[a];
      }
      cross = cross && crosses_box(f.overlay.lower, f.overlay.upper, o, d, r.tnear[l], r.tfar[l]);
    }
    out[l] = cross ? -1 : 0;
    any |= cross;
  }
  return any;
}

// Closest hit against the solid scene, then the overlay for the lanes that can reach it before
// their solid hit (Embree only writes the hit of lanes where it finds a closer one).
// Packets are 4x2 blocks of neighbouring pixels (or one pixel's AO rays): coherent.
RTCIntersectContext coherent_context() {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  return ctx;
}

void intersect8(const Frame& f, const int* valid, RTCRayHit8& rh) {
  RTCIntersectContext ctx = coherent_context();
  rtcIntersect8(valid, f.solid, &ctx, &rh);
  if (!f.overlay.scene) return;
  alignas(32) int ov[kLanes];
  if (overlay_lanes(f, rh.ray, valid, ov)) rtcIntersect8(ov, f.overlay.scene.get(), &ctx, &rh);
}

// Any hit: occluded lanes get tfar = -inf, as from rtcOccluded8.
void occluded8(const Frame& f, const int* valid, RTCRay8& r) {
  RTCIntersectContext ctx = coherent_context();
  rtcOccluded8(valid, f.solid, &ctx, &r);
  if (!f.overlay.scene) return;
  alignas(32) int ov[kLanes];
  if (overlay_lanes(f, r, valid, ov)) rtcOccluded8(ov, f.overlay.scene.get(), &ctx, &r);
}

// What the lanes of one packet see, structure-of-arrays. Sky lanes have hit = 0, t = depth =
// inf and class kPixelBackground; the other fields are only read for hit lanes.
struct Lanes {
  int hit[kLanes];
  float px[kLanes], py[kLanes], pz[kLanes];  // hit point
  float nx[kLanes], ny[kLanes], nz[kLanes];  // unit normal facing the ray
  float ar[kLanes], ag[kLanes], ab[kLanes];  // albedo (linear)
  float t[kLanes];                           // distance from the ray origin, metres
  float depth[kLanes];                       // view depth (along the camera's forward axis)
  uint8_t cls[kLanes];
};

// Fills the primary rays of one packet (pixel positions sx, sy) in place.
void primary_rays(const Frame& f, const float* sx, const float* sy, RTCRayHit8& rh) {
  for (int l = 0; l < kLanes; ++l) {
    const Eigen::Vector3f v = f.ray_base + sx[l] * f.ray_dx + sy[l] * f.ray_dy;
    const Eigen::Vector3f o = f.ortho ? v : f.eye;
    const Eigen::Vector3f d = f.ortho ? f.fwd : v;
    rh.ray.org_x[l] = o.x(), rh.ray.org_y[l] = o.y(), rh.ray.org_z[l] = o.z();
    rh.ray.dir_x[l] = d.x(), rh.ray.dir_y[l] = d.y(), rh.ray.dir_z[l] = d.z();
    rh.ray.tnear[l] = f.tnear;
    // Clipped at the analytic ground plane (a hair beyond, so geometry on it still wins the
    // tie in resolve()): rays towards the ground stop traversing where they meet it.
    float tfar = f.tfar;
    if (f.ground && d.z() < 0.0f) {
      const float tg = (f.floor_z - o.z()) / d.z();
      if (tg > 0.0f) tfar = std::min(tfar, tg * 1.0001f + 1e-4f);
    }
    rh.ray.tfar[l] = tfar;
    rh.ray.time[l] = 0.0f;
    rh.ray.mask[l] = 0xFFFFFFFFu;
    rh.ray.id[l] = 0;
    rh.ray.flags[l] = 0;
    rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
  }
}

// Resolves what each valid lane of a traced packet sees: geometry, the ground plane or sky.
void resolve(const Frame& f, const RTCRayHit8& rh, const int* valid, Lanes& s) {
  for (int l = 0; l < kLanes; ++l) {
    s.hit[l] = 0;
    s.t[l] = kInf;
    s.depth[l] = kInf;
    s.cls[l] = kPixelBackground;
    if (!valid[l]) continue;
    const float ox = rh.ray.org_x[l], oy = rh.ray.org_y[l], oz = rh.ray.org_z[l];
    const float dx = rh.ray.dir_x[l], dy = rh.ray.dir_y[l], dz = rh.ray.dir_z[l];
    const unsigned geom = rh.hit.geomID[l];
    // The ground plane is analytic: nearer than any hit -> ground.
    float t_ground = kInf;
    if (f.ground && dz < -1e-6f) {
      const float tg = (f.floor_z - oz) / dz;
      if (tg > 0.0f) t_ground = tg;
    }
    float t;
    if (geom != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar[l] <= t_ground) {
      t = rh.ray.tfar[l];
      float nx = rh.hit.Ng_x[l], ny = rh.hit.Ng_y[l], nz = rh.hit.Ng_z[l];
      const float len2 = nx * nx + ny * ny + nz * nz;
      if (len2 > 0.0f) {
        const float inv = 1.0f / std::sqrt(len2);
        nx *= inv, ny *= inv, nz *= inv;
      } else {
        const float inv = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
        nx = -dx * inv, ny = -dy * inv, nz = -dz * inv;
      }
      if (nx * dx + ny * dy + nz * dz > 0.0f) nx = -nx, ny = -ny, nz = -nz;
      s.nx[l] = nx, s.ny[l] = ny, s.nz[l] = nz;
      s.px[l] = ox + t * dx, s.py[l] = oy + t * dy, s.pz[l] = oz + t * dz;
      const unsigned prim = rh.hit.primID[l];
      const Eigen::Vector3f* albedo;
      switch (geom) {
        case GeomId::kVoxels: {
          const Material& m = f.geom.materials[f.geom.voxels.triangle_class[prim]];
          s.cls[l] = m.pixel_class;
          albedo = &m.albedo;
          if (m.pattern == SurfacePattern::Stripes) {
            const float u = (s.px[l] + s.py[l] + s.pz[l]) * (1.0f / 0.35f);
            if (u - fast_floor(u) < 0.5f) albedo = &m.albedo2;
          }
          break;
        }
        case GeomId::kEgo:
          s.cls[l] = kPixelEgo;
          albedo = f.geom.ego.colors.empty() ? &f.geom.ego_color : &f.geom.ego.colors[prim];
          break;
        case GeomId::kTubes:
          s.cls[l] = kPixelTrajectory;
          albedo = &f.overlay.tube_colors[prim];
          break;
        default:
          s.cls[l] = kPixelTrajectory;
          albedo = &f.overlay.marker_colors[prim];
          break;
      }
      s.ar[l] = albedo->x(), s.ag[l] = albedo->y(), s.ab[l] = albedo->z();
    } else if (t_ground < kInf) {
      t = t_ground;
      s.nx[l] = 0.0f, s.ny[l] = 0.0f, s.nz[l] = 1.0f;
      s.px[l] = ox + t * dx, s.py[l] = oy + t * dy, s.pz[l] = f.floor_z;
      s.ar[l] = f.ground_albedo.x(), s.ag[l] = f.ground_albedo.y(), s.ab[l] = f.ground_albedo.z();
      s.cls[l] = kPixelGround;
    } else {
      continue;
    }
    s.hit[l] = 1;
    const float dlen = std::sqrt(dx * dx + dy * dy + dz * dz);
    s.t[l] = t * dlen;
    s.depth[l] = f.ortho ? t * (dx * f.fwd.x() + dy * f.fwd.y() + dz * f.fwd.z()) : t;
  }
}

// Faint lines on voxel boundaries: readable cubes on greedy-merged faces. Fades out when a
// voxel spans only a few pixels so distant faces do not alias into moire.
inline float edge_factor(const Frame& f, const Lanes& s, int l) {
  const float vs = f.voxel_size;
  const float footprint = f.ortho ? f.pixel_angle : s.t[l] * f.pixel_angle;  // metres per pixel
  const float fade = std::clamp(1.6f - footprint / vs * 4.0f, 0.0f, 1.0f);
  if (fade <= 0.0f) return 1.0f;
  const float inv = 1.0f / vs;
  const float g[3] = {(s.px[l] - f.grid_origin.x()) * inv, (s.py[l] - f.grid_origin.y()) * inv,
                      (s.pz[l] - f.grid_origin.z()) * inv};
  const float n[3] = {s.nx[l], s.ny[l], s.nz[l]};
  float dist = 1.0f;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(n[a]) > 0.5f) continue;
    const float fr = g[a] - fast_floor(g[a]);
    dist = std::min(dist, std::min(fr, 1.0f - fr));
  }
  const float w = std::max(0.035f, 0.9f * footprint * inv);
  return dist < w ? 1.0f - 0.22f * fade : 1.0f;
}

// A packet whose lanes are all well-formed (Embree's debug checks look at every lane).
inline void clear_ray8(RTCRay8& r) {
  for (int l = 0; l < kLanes; ++l) {
    r.org_x[l] = r.org_y[l] = r.org_z[l] = 0.0f;
    r.dir_x[l] = r.dir_y[l] = 0.0f;
    r.dir_z[l] = 1.0f;
    r.tnear[l] = 0.0f;
    r.tfar[l] = 0.0f;
    r.time[l] = 0.0f;
    r.mask[l] = 0xFFFFFFFFu;
    r.id[l] = 0;
    r.flags[l] = 0;
  }
}

// Sun visibility (0 or 1) of each lane from one shadow ray towards `sun`.
void sun_visibility(const Frame& f, const Lanes& s, const Eigen::Vector3f& sun, float* vis) {
  if (!f.shadows) {
    for (int l = 0; l < kLanes; ++l) vis[l] = 1.0f;
    return;
  }
  alignas(64) RTCRay8 r;
  alignas(32) int v[kLanes];
  bool any = false;
  for (int l = 0; l < kLanes; ++l) {
    const bool lit = s.hit[l] && s.nx[l] * sun.x() + s.ny[l] * sun.y() + s.nz[l] * sun.z() > 0.0f;
    v[l] = lit ? -1 : 0;
    vis[l] = lit ? 1.0f : 0.0f;
    any |= lit;
    // Every lane well-formed (unlit ones are masked off but Embree may still read them).
    r.org_x[l] = lit ? s.px[l] + 2e-3f * s.nx[l] : 0.0f;
    r.org_y[l] = lit ? s.py[l] + 2e-3f * s.ny[l] : 0.0f;
    r.org_z[l] = lit ? s.pz[l] + 2e-3f * s.nz[l] : 0.0f;
    r.dir_x[l] = sun.x(), r.dir_y[l] = sun.y(), r.dir_z[l] = sun.z();
    r.tnear[l] = 0.0f, r.tfar[l] = 1e6f, r.time[l] = 0.0f;
    r.mask[l] = 0xFFFFFFFFu, r.id[l] = 0, r.flags[l] = 0;
  }
  if (!any) return;
  occluded8(f, v, r);
  for (int l = 0; l < kLanes; ++l)
    if (v[l] && r.tfar[l] < 0.0f) vis[l] = 0.0f;
}

// Ambient occlusion of each hit lane: cosine-weighted rays over the hemisphere, the pattern
// rotated per pixel. Interleaved over each 2x2 pixel quad of the packet: pixel k of a quad
// (k = 0..3) traces the pattern's directions j = k, k + 4, ..., and pools the results of the
// quad's pixels that lie on its plane nearby (same normal, < 0.05 m off the plane, within a
// quarter of the AO radius); directions no compatible pixel traced (silhouettes, corners) the
// pixel then traces itself. Every pixel thus gets at least ao_samples rays, for about a quarter
// of the rays on flat faces.
// Not inlined: its ray lists would make every packet's stack frame 4 KB larger.
__attribute__((noinline)) void ambient_occlusion(const Frame& f, const Lanes& s, const float* sx,
                                                 const float* sy, int subsample, float* ao) {
  for (int l = 0; l < kLanes; ++l) ao[l] = 1.0f;
  if (!f.ao) return;
  const int n = f.ao_samples;
  const int group = n >= 4 ? 4 : 1;  // fewer rays than pixels per quad: no interleaving
  Eigen::Vector3f org[kLanes], nrm[kLanes], tang[kLanes], bitang[kLanes];
  float rc[kLanes], rs[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    if (!s.hit[l]) continue;
    nrm[l] = Eigen::Vector3f(s.nx[l], s.ny[l], s.nz[l]);
    embree::tangent_frame(nrm[l], tang[l], bitang[l]);
    const float rot =
        2.0f * kPi * embree::pixel_noise(sx[l] * 4.0f + subsample, sy[l] * 4.0f + subsample * 7.0f);
    rc[l] = std::cos(rot), rs[l] = std::sin(rot);
    org[l] = Eigen::Vector3f(s.px[l], s.py[l], s.pz[l]) + 2e-3f * nrm[l];
  }
  // Rays to trace as (lane, sample) pairs, in packets of 8.
  int unoccluded[kLanes] = {}, traced[kLanes] = {};
  uint64_t done[kLanes] = {};  // per lane: sample indices traced by the lane itself
  auto trace_jobs = [&](const int* job_lane, const int* job_sample, int jobs) {
    for (int j0 = 0; j0 < jobs; j0 += kLanes) {
      alignas(64) RTCRay8 r;
      clear_ray8(r);
      alignas(32) int v[kLanes];
      for (int k = 0; k < kLanes; ++k) {
        v[k] = j0 + k < jobs ? -1 : 0;
        if (!v[k]) continue;
        const int l = job_lane[j0 + k];
        // Sample j's azimuth phi_j plus the pixel's rotation, by the angle-addition formulas
        // (one sincos per pixel instead of one per ray).
        const AoSample& h = f.ao_pattern[job_sample[j0 + k]];
        const float c = h.cos_phi * rc[l] - h.sin_phi * rs[l];
        const float sn = h.sin_phi * rc[l] + h.cos_phi * rs[l];
        const Eigen::Vector3f d = (h.r * c) * tang[l] + (h.r * sn) * bitang[l] + h.z * nrm[l];
        r.org_x[k] = org[l].x(), r.org_y[k] = org[l].y(), r.org_z[k] = org[l].z();
        r.dir_x[k] = d.x(), r.dir_y[k] = d.y(), r.dir_z[k] = d.z();
        r.tfar[k] = f.ao_radius;
      }
      occluded8(f, v, r);
      for (int k = 0; k < kLanes; ++k) {
        if (!v[k]) continue;
        const int l = job_lane[j0 + k];
        unoccluded[l] += r.tfar[k] >= 0.0f;
        ++traced[l];
      }
    }
  };
  int job_lane[kLanes * 64], job_sample[kLanes * 64], jobs = 0;
  // Step: each pixel's share of the pattern (2x2 quads: lanes {0,1,4,5} and {2,3,6,7}).
  auto quad_index = [](int l) { return (l % 2) + 2 * (l / kBlockW); };
  for (int l = 0; l < kLanes; ++l) {
    if (!s.hit[l]) continue;
    for (int j = group == 4 ? quad_index(l) : 0; j < n; j += group) {
      job_lane[jobs] = l, job_sample[jobs] = j, ++jobs;
      done[l] |= uint64_t(1) << j;
    }
  }
  trace_jobs(job_lane, job_sample, jobs);
  if (group == 1) {
    for (int l = 0; l < kLanes; ++l)
      if (s.hit[l]) ao[l] = 0.25f + 0.75f * float(unoccluded[l]) / float(n);
    return;
  }
  // Step: pool within the quad; trace what no compatible pixel covered.
  int pooled_free[kLanes] = {}, pooled_traced[kLanes] = {};
  jobs = 0;
  const float near2 = 0.0625f * f.ao_radius * f.ao_radius;
  for (int l = 0; l < kLanes; ++l) {
    if (!s.hit[l]) continue;
    const int base = (l % kBlockW) / 2 * 2;  // first column of l's quad
    uint64_t covered = 0;
    for (int m : {base, base + 1, base + kBlockW, base + kBlockW + 1}) {
      if (!s.hit[m]) continue;
      if (m != l) {
        const Eigen::Vector3f dp = org[m] - org[l];
        if (nrm[l].dot(nrm[m]) < 0.95f || std::abs(nrm[l].dot(dp)) > 0.05f ||
            dp.squaredNorm() > near2)
          continue;
      }
      covered |= done[m];
      pooled_free[l] += unoccluded[m];
      pooled_traced[l] += traced[m];
    }
    for (int j = 0; j < n; ++j)
      if (!(covered >> j & 1u)) job_lane[jobs] = l, job_sample[jobs] = j, ++jobs;
  }
  // The extra rays count for their own pixel only.
  for (int l = 0; l < kLanes; ++l) unoccluded[l] = traced[l] = 0;
  trace_jobs(job_lane, job_sample, jobs);
  for (int l = 0; l < kLanes; ++l)
    if (s.hit[l])
      ao[l] = 0.25f + 0.75f * float(pooled_free[l] + unoccluded[l]) /
                          float(std::max(1, pooled_traced[l] + traced[l]));
}

// Traces and shades one packet of primary rays at pixel positions (sx, sy); writes linear
// colour and coverage per lane, and what each lane sees into `s`.
void shade_packet(const Frame& f, const int* valid, int subsample, const float* sx, const float* sy,
                  float (*color)[kLanes], float* coverage, Lanes& s) {
  alignas(64) RTCRayHit8 rh;
  primary_rays(f, sx, sy, rh);
  intersect8(f, valid, rh);
  resolve(f, rh, valid, s);

  float vis[kLanes], ao[kLanes];
  sun_visibility(f, s, f.sun_dirs[subsample], vis);
  if (f.ao) {
    ambient_occlusion(f, s, sx, sy, subsample, ao);
  } else {
    for (int l = 0; l < kLanes; ++l) ao[l] = 1.0f;
  }

  // Step: compose.
  for (int l = 0; l < kLanes; ++l) {
    if (!valid[l]) continue;
    Eigen::Vector3f c;
    coverage[l] = 1.0f;
    if (!s.hit[l]) {
      if (f.transparent) {
        c.setZero();
        coverage[l] = 0.0f;
      } else if (f.solid_background) {
        c = f.solid_bg;
      } else {
        c = sky_radiance(
            f.rig, Eigen::Vector3f(rh.ray.dir_x[l], rh.ray.dir_y[l], rh.ray.dir_z[l]).normalized());
      }
    } else {
      c = shade_surface(f.rig, Eigen::Vector3f(s.ar[l], s.ag[l], s.ab[l]),
                        Eigen::Vector3f(s.nx[l], s.ny[l], s.nz[l]), vis[l], ao[l]);
      if (f.edges && s.cls[l] < kNumSemanticClasses + 4) c *= edge_factor(f, s, l);
      if (f.haze) c = f.haze_table.apply(c, s.t[l]);
    }
    color[0][l] = c.x(), color[1][l] = c.y(), color[2][l] = c.z();
  }
}

class EmbreeRenderer final : public Renderer {
 public:
  EmbreeRenderer() : threads_(std::max(1u, std::thread::hardware_concurrency())) {
    device_.reset(rtcNewDevice(nullptr));
    if (!device_) throw Error("renderer", "Embree device creation failed");
  }

  Backend backend() const override { return Backend::Embree; }

  std::string description() const override {
    return "embree " + std::to_string(RTC_VERSION_MAJOR) + "." + std::to_string(RTC_VERSION_MINOR) +
           "." + std::to_string(RTC_VERSION_PATCH) + ", " + std::to_string(threads_) +
           " threads, 8-ray packets";
  }

  using Renderer::render;
  RenderOutput render(const PreparedScene& prepared, const Camera& camera) override {
    const auto t0 = std::chrono::steady_clock::now();
    camera.validate();
    const RenderScene& scene = prepared.scene;
    const bool bev = scene.quality.fast_bev && is_top_down(camera);
    std::optional<SceneGeometry> own_geometry;
    if (!bev && !prepared.voxel_mesh) own_geometry = build_scene_geometry(scene);
    const SceneGeometry& geom = own_geometry ? *own_geometry : prepared.geometry;
    RenderOutput out;
    if (bev) {
      out = render_bev(scene, geom, camera);
    } else {
      // Consecutive frames of one scene (orbits, several views of a frame, benchmarks) share
      // their mesh: the BVH (~8 ms for a full frame here) is rebuilt only when the triangles
      // change, which a byte comparison (~2 MB of positions and indices) finds exactly.
      if (!solid_.matches(geom)) {
        solid_ = {};
        solid_ = embree::build_solid_scene(device_.get(), geom);
      }
      const embree::OverlayScene overlay = embree::build_overlay_scene(device_.get(), geom);
      out = trace(scene, geom, overlay, camera);
    }
    out.milliseconds =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

 private:
  RenderOutput trace(const RenderScene& scene, const SceneGeometry& geom,
                     const embree::OverlayScene& overlay, const Camera& cam) {
    RenderOutput out;
    const int W = cam.width, H = cam.height;
    out.color = ImageRGBA(W, H);
    if (scene.outputs.depth) out.depth = Buffer2D<float>(W, H, kInf);
    if (scene.outputs.class_id) out.class_id = Buffer2D<uint8_t>(W, H, kPixelBackground);

    Frame f(scene, geom, solid_.scene.get(), overlay, cam);
    f.rig = make_light_rig(scene.light);
    f.ss = scene.quality.supersample;
    f.shadows = scene.light.shadows;
    f.ao = scene.quality.ambient_occlusion;
    f.ao_samples = scene.quality.ao_samples;
    f.ao_radius = scene.quality.ao_radius;
    f.ao_pattern = embree::ao_samples(f.ao_samples);
    f.edges = scene.quality.voxel_edges;
    f.eye = cam.eye;
    f.fwd = cam.forward();
    const Eigen::Vector3f right = cam.right(), up = cam.true_up();
    f.ortho = cam.projection == ProjectionKind::Orthographic;
    const float tan_y = std::tan(cam.fov_y_deg * kPi / 360.0f);
    // Normalised device coordinates nx = 2 px / W - 1, ny = 1 - 2 py / H.
    const float half_w = f.ortho ? 0.5f * cam.ortho_height * cam.aspect() : tan_y * cam.aspect();
    const float half_h = f.ortho ? 0.5f * cam.ortho_height : tan_y;
    f.ray_base = (f.ortho ? f.eye : f.fwd) - half_w * right + half_h * up;
    f.ray_dx = (2.0f * half_w / float(W)) * right;
    f.ray_dy = (-2.0f * half_h / float(H)) * up;
    f.tnear = f.ortho ? 0.0f : cam.near_clip;
    f.tfar = cam.far_clip;
    f.pixel_angle = f.ortho ? cam.ortho_height / float(H) : 2.0f * tan_y / float(H);
    f.ground = scene.background.ground_plane;
    f.floor_z = geom.floor_z;
    f.voxel_size = geom.voxels.empty() ? 0.4f : scene.grid.spec.voxel_size;
    f.grid_origin = scene.grid.spec.origin;
    f.out = &out;
    f.transparent = scene.background.kind == BackgroundKind::Transparent;
    f.solid_background = scene.background.kind == BackgroundKind::Solid;
    f.ground_albedo = srgb_to_linear(scene.background.ground_color);
    f.solid_bg = srgb_to_linear(scene.background.color);
    f.haze = scene.background.kind == BackgroundKind::Sky && !f.ortho;
    if (f.haze) f.haze_table.build();
    // Sun disk samples: with supersampling each subsample sees a slightly different sun
    // direction (about 2.5 degrees wide), which turns hard shadow edges into soft penumbrae.
    const int nsub = f.ss * f.ss;
    const auto disk = embree::hammersley(nsub);
    Eigen::Vector3f st, sb;
    embree::tangent_frame(f.rig.sun_dir, st, sb);
    for (int s = 0; s < nsub; ++s) {
      if (nsub == 1 || !scene.quality.soft_shadows) {
        f.sun_dirs.push_back(f.rig.sun_dir);
        continue;
      }
      const float r = 0.022f * std::sqrt(disk[s].x()), phi = 2.0f * kPi * disk[s].y();
      f.sun_dirs.push_back(
          (f.rig.sun_dir + r * std::cos(phi) * st + r * std::sin(phi) * sb).normalized());
    }

    const int bx_count = (W + kBlockW - 1) / kBlockW, by_count = (H + kBlockH - 1) / kBlockH;
    const int blocks = bx_count * by_count;
    std::atomic<int> next{0};
    auto worker = [&]() {
      // Embree asks for flush-to-zero / denormals-are-zero; restored so the caller's thread
      // keeps its own floating-point mode.
      const unsigned mxcsr = _mm_getcsr();
      _mm_setcsr(mxcsr | 0x8040u);
      constexpr int kChunk = 8;  // blocks per grab, a row segment for coherence
      for (;;) {
        const int first = next.fetch_add(kChunk);
        if (first >= blocks) break;
        for (int b = first; b < std::min(blocks, first + kChunk); ++b)
          render_block(f, b % bx_count, b / bx_count);
      }
      _mm_setcsr(mxcsr);
    };
    // Threads are started per frame: ~0.07 ms (measured) against a frame of ~200 ms, and nothing
    // idles between frames.
    std::vector<std::thread> pool;
    for (int t = 1; t < threads_; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    return out;
  }

  static void render_block(const Frame& f, int bx, int by) {
    const int W = f.cam.width, H = f.cam.height;
    alignas(32) int valid[kLanes];
    float pxc[kLanes], pyc[kLanes];
    float accum[3][kLanes] = {}, cover[kLanes] = {};
    for (int l = 0; l < kLanes; ++l) {
      const int x = bx * kBlockW + l % kBlockW, y = by * kBlockH + l / kBlockW;
      valid[l] = (x < W && y < H) ? -1 : 0;
      pxc[l] = float(x);
      pyc[l] = float(y);
    }
    const int ss = f.ss;
    const bool centre_in_pattern = ss % 2 == 1;
    const bool need_buffers = f.scene.outputs.depth || f.scene.outputs.class_id;
    Lanes centre, s;
    for (int sy = 0; sy < ss; ++sy)
      for (int sx = 0; sx < ss; ++sx) {
        float px[kLanes], py[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          px[l] = pxc[l] + (sx + 0.5f) / ss;
          py[l] = pyc[l] + (sy + 0.5f) / ss;
        }
        float c[3][kLanes], cov[kLanes];
        shade_packet(f, valid, sy * ss + sx, px, py, c, cov, s);
        for (int l = 0; l < kLanes; ++l) {
          if (!valid[l]) continue;
          for (int k = 0; k < 3; ++k) accum[k][l] += c[k][l] * cov[l];
          cover[l] += cov[l];
        }
        if (need_buffers && centre_in_pattern && sx == ss / 2 && sy == ss / 2) centre = s;
      }
    if (need_buffers && !centre_in_pattern) {
      // Even supersampling has no sample at the pixel centre: trace one primary packet there.
      alignas(64) RTCRayHit8 rh;
      float px[kLanes], py[kLanes];
      for (int l = 0; l < kLanes; ++l) px[l] = pxc[l] + 0.5f, py[l] = pyc[l] + 0.5f;
      primary_rays(f, px, py, rh);
      intersect8(f, valid, rh);
      resolve(f, rh, valid, centre);
    }
    const float inv = 1.0f / float(ss * ss);
    for (int l = 0; l < kLanes; ++l) {
      if (!valid[l]) continue;
      const int x = int(pxc[l]), y = int(pyc[l]);
      uint8_t* o = f.out->color.at(x, y);
      const float w = cover[l] > 0.0f ? 1.0f / cover[l] : 0.0f;
      o[0] = linear_to_srgb8(accum[0][l] * w);
      o[1] = linear_to_srgb8(accum[1][l] * w);
      o[2] = linear_to_srgb8(accum[2][l] * w);
      o[3] = uint8_t(cover[l] * inv * 255.0f + 0.5f);
      if (f.scene.outputs.class_id) f.out->class_id.at(x, y) = centre.cls[l];
      // View depth: distance along the forward axis (ortho rays start on the image plane).
      if (f.scene.outputs.depth) f.out->depth.at(x, y) = centre.depth[l];
    }
  }

  embree::DevicePtr device_;
  embree::SolidScene solid_;  // the last frame's voxels + ego BVH, reused while they match
  int threads_;
};

}  // namespace

std::unique_ptr<Renderer> create_embree_renderer() {
  return std::make_unique<EmbreeRenderer>();
}

}  // namespace occ
