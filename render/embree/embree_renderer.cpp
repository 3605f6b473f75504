// Embree backend: primary, shadow and ambient-occlusion rays in coherent 8-ray packets over 4x2
// pixel blocks, blocks handed out to one worker per core through an atomic counter.
#include <embree3/rtcore.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "render/backend_factories.h"
#include "render/bev.h"
#include "render/embree/embree_handles.h"
#include "render/embree/embree_scene.h"
#include "render/scene_geometry.h"
#include "render/shading.h"
#include "scenes/error.h"

namespace occ {
namespace {

using embree::GeomId;
// 8-ray packets over 4x2 pixel blocks: 8 is the native width on AVX2 (no AVX-512 here), where
// Embree runs 16-wide packets as two halves (~13 % slower on primary rays, measured).
constexpr int kLanes = 8;
constexpr int kBlockW = 4, kBlockH = 2;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPi = 3.14159265358979f;

// Low-discrepancy points in [0,1)^2 (Hammersley) for AO and sun-disk samples.
std::vector<Eigen::Vector2f> hammersley(int n) {
  std::vector<Eigen::Vector2f> pts(n);
  for (int i = 0; i < n; ++i) {
    uint32_t b = uint32_t(i);
    b = (b << 16u) | (b >> 16u);
    b = ((b & 0x55555555u) << 1u) | ((b & 0xAAAAAAAAu) >> 1u);
    b = ((b & 0x33333333u) << 2u) | ((b & 0xCCCCCCCCu) >> 2u);
    b = ((b & 0x0F0F0F0Fu) << 4u) | ((b & 0xF0F0F0F0u) >> 4u);
    b = ((b & 0x00FF00FFu) << 8u) | ((b & 0xFF00FF00u) >> 8u);
    pts[i] = Eigen::Vector2f((i + 0.5f) / n, float(b) * 2.3283064e-10f);
  }
  return pts;
}

// Per-pixel rotation of the sample pattern (interleaved gradient noise): structured noise
// that supersampling averages out quickly, deterministic so golden images are stable.
inline float pixel_noise(float x, float y) {
  const float f = 52.9829189f * std::fmod(0.06711056f * x + 0.00583715f * y, 1.0f);
  return f - std::floor(f);
}

inline void tangent_frame(const Eigen::Vector3f& n, Eigen::Vector3f& t, Eigen::Vector3f& b) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float bb = n.x() * n.y() * a;
  t = Eigen::Vector3f(1.0f + sign * n.x() * n.x() * a, sign * bb, -sign * n.x());
  b = Eigen::Vector3f(bb, sign + n.y() * n.y() * a, -n.y());
}

// Trivially constructible on purpose: arrays of kLanes are made per packet, and resolve() /
// miss() set every field that is read.
// One cosine-weighted hemisphere direction in the local frame: radius r = sqrt(u) in the tangent
// plane at azimuth phi, height z = sqrt(1 - u).
struct AoSample {
  float r, z, cos_phi, sin_phi;
};

std::vector<AoSample> ao_samples(int n) {
  std::vector<AoSample> out;
  for (const auto& h : hammersley(n)) {
    const float phi = 2.0f * kPi * h.y();
    out.push_back(
        {std::sqrt(h.x()), std::sqrt(std::max(0.0f, 1.0f - h.x())), std::cos(phi), std::sin(phi)});
  }
  return out;
}

struct Surface {
  bool hit;  // anything but sky
  Eigen::Vector3f p, n, albedo;
  float t;      // distance from the ray origin, metres
  float depth;  // view depth (along the camera's forward axis)
  uint8_t pixel_class;
};

inline Surface miss() {
  Surface s;
  s.hit = false;
  s.t = kInf;
  s.depth = kInf;
  s.pixel_class = kPixelBackground;
  return s;
}

// Everything one frame needs, shared read-only by the workers.
struct Frame {
  Frame(const RenderScene& s, const SceneGeometry& g, const embree::TracedScene& t, const Camera& c)
      : scene(s), geom(g), traced(t), cam(c) {}
  const RenderScene& scene;
  const SceneGeometry& geom;
  const embree::TracedScene& traced;
  const Camera& cam;
  LightRig rig;
  int ss = 1;
  bool shadows = true, ao = false, edges = true;
  int ao_samples = 0;
  float ao_radius = 1.0f;
  std::vector<AoSample> ao_pattern;
  std::vector<Eigen::Vector3f> sun_dirs;  // per subsample (jittered over the sun disk)
  float pixel_angle = 0.0f;               // radians per pixel (perspective), metres (ortho)
  Eigen::Vector3f eye, fwd, right, up;
  float tan_y = 0.0f, aspect = 1.0f, half_h = 1.0f;
  bool ortho = false;
  RenderOutput* out = nullptr;
  bool transparent = false;
  Eigen::Vector3f ground_albedo;
  Eigen::Vector3f solid_bg;
};

inline void primary_ray(const Frame& f, float px, float py, Eigen::Vector3f& o,
                        Eigen::Vector3f& d) {
  const float nx = 2.0f * px / float(f.cam.width) - 1.0f;
  const float ny = 1.0f - 2.0f * py / float(f.cam.height);
  if (f.ortho) {
    o = f.eye + (nx * f.half_h * f.aspect) * f.right + (ny * f.half_h) * f.up;
    d = f.fwd;
  } else {
    // Not normalised: Embree does not need unit directions, and with dot(d, fwd) = 1 the hit
    // distance t is directly the view depth.
    o = f.eye;
    d = f.fwd + (nx * f.tan_y * f.aspect) * f.right + (ny * f.tan_y) * f.up;
  }
}

// A packet whose lanes are all well-formed (Embree's debug checks look at every lane).
RTCRay8 empty_packet() {
  RTCRay8 r;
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
  return r;
}

// Resolves what lane l of a traced packet sees (geometry, ground plane or sky).
Surface resolve(const Frame& f, const RTCRayHit8& rh, int l) {
  Surface s = miss();
  const Eigen::Vector3f o(rh.ray.org_x[l], rh.ray.org_y[l], rh.ray.org_z[l]);
  const Eigen::Vector3f d(rh.ray.dir_x[l], rh.ray.dir_y[l], rh.ray.dir_z[l]);
  float t = rh.ray.tfar[l];
  const unsigned geom = rh.hit.geomID[l];
  // The ground plane is analytic: nearer than any hit -> ground.
  float t_ground = kInf;
  if (f.scene.background.ground_plane && d.z() < -1e-6f) {
    const float tg = (f.geom.floor_z - o.z()) / d.z();
    if (tg > 0.0f) t_ground = tg;
  }
  const float dlen = d.norm();
  if (geom != RTC_INVALID_GEOMETRY_ID && t <= t_ground) {
    s.hit = true;
    s.t = t * dlen;
    s.depth = t * d.dot(f.fwd);
    s.p = o + t * d;
    Eigen::Vector3f n(rh.hit.Ng_x[l], rh.hit.Ng_y[l], rh.hit.Ng_z[l]);
    const float len = n.norm();
    n = len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f(-d);
    if (n.dot(d) > 0.0f) n = -n;
    s.n = n;
    const unsigned prim = rh.hit.primID[l];
    switch (geom) {
      case GeomId::kVoxels: {
        const Material& m = f.geom.materials[f.geom.voxels.triangle_class[prim]];
        s.pixel_class = m.pixel_class;
        s.albedo = m.albedo;
        if (m.pattern == SurfacePattern::Stripes) {
          const float u = (s.p.x() + s.p.y() + s.p.z()) * (1.0f / 0.35f);
          if (u - std::floor(u) < 0.5f) s.albedo = m.albedo2;
        }
        break;
      }
      case GeomId::kEgo:
        s.pixel_class = kPixelEgo;
        s.albedo = f.geom.ego.colors.empty() ? f.geom.ego_color : f.geom.ego.colors[prim];
        break;
      case GeomId::kTubes:
        s.pixel_class = kPixelTrajectory;
        s.albedo = f.traced.tube_colors[prim];
        break;
      default:
        s.pixel_class = kPixelTrajectory;
        s.albedo = f.traced.marker_colors[prim];
        break;
    }
  } else if (t_ground < kInf) {
    s.hit = true;
    s.t = t_ground * dlen;
    s.depth = t_ground * d.dot(f.fwd);
    s.p = o + t_ground * d;
    s.n = Eigen::Vector3f::UnitZ();
    s.albedo = f.ground_albedo;
    s.pixel_class = kPixelGround;
  }
  return s;
}

// Faint lines on voxel boundaries: readable cubes on greedy-merged faces. Fades out when a
// voxel spans only a few pixels so distant faces do not alias into moire.
inline float edge_factor(const Frame& f, const Surface& s) {
  const float vs = f.geom.voxels.empty() ? 0.4f : f.scene.grid.spec.voxel_size;
  const float footprint = f.ortho ? f.pixel_angle : s.t * f.pixel_angle;  // metres per pixel
  const float fade = std::clamp(1.6f - footprint / vs * 4.0f, 0.0f, 1.0f);
  if (fade <= 0.0f) return 1.0f;
  const Eigen::Vector3f g = (s.p - f.scene.grid.spec.origin) / vs;
  float dist = 1.0f;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(s.n[a]) > 0.5f) continue;
    const float fr = g[a] - std::floor(g[a]);
    dist = std::min(dist, std::min(fr, 1.0f - fr));
  }
  const float w = std::max(0.035f, 0.9f * footprint / vs);
  return dist < w ? 1.0f - 0.22f * fade : 1.0f;
}

// Traces one packet (already filled primary rays) and writes shaded colours and lane results.
void shade_packet(const Frame& f, RTCRayHit8& rh, const int* valid, int subsample, const float* px,
                  const float* py, Eigen::Vector3f* color, float* coverage, Surface* surf) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect8(valid, f.traced.scene.get(), &ctx, &rh);

  for (int l = 0; l < kLanes; ++l) surf[l] = valid[l] ? resolve(f, rh, l) : miss();

  // Step: sun visibility from one shadow ray per lit lane.
  float sun_vis[kLanes];
  const Eigen::Vector3f& sun = f.sun_dirs[subsample];
  if (f.shadows) {
    alignas(64) RTCRay8 shadow = empty_packet();
    alignas(64) int shadow_valid[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const bool lit = valid[l] && surf[l].hit && surf[l].n.dot(sun) > 0.0f;
      shadow_valid[l] = lit ? -1 : 0;
      sun_vis[l] = lit ? 1.0f : 0.0f;
      if (!lit) continue;
      const Eigen::Vector3f o = surf[l].p + 2e-3f * surf[l].n;
      shadow.org_x[l] = o.x(), shadow.org_y[l] = o.y(), shadow.org_z[l] = o.z();
      shadow.dir_x[l] = sun.x(), shadow.dir_y[l] = sun.y(), shadow.dir_z[l] = sun.z();
      shadow.tnear[l] = 0.0f, shadow.tfar[l] = 1e6f, shadow.time[l] = 0.0f;
      shadow.mask[l] = 0xFFFFFFFFu, shadow.id[l] = 0, shadow.flags[l] = 0;
    }
    RTCIntersectContext sctx;
    rtcInitIntersectContext(&sctx);
    rtcOccluded8(shadow_valid, f.traced.scene.get(), &sctx, &shadow);
    for (int l = 0; l < kLanes; ++l)
      if (shadow_valid[l] && shadow.tfar[l] < 0.0f) sun_vis[l] = 0.0f;
  } else {
    for (int l = 0; l < kLanes; ++l) sun_vis[l] = 1.0f;
  }

  // Step: ambient occlusion, cosine-weighted over the hemisphere, pattern rotated per pixel.
  float ao[kLanes];
  for (int l = 0; l < kLanes; ++l) ao[l] = 1.0f;
  if (f.ao) {
    float unoccluded[kLanes] = {};
    Eigen::Vector3f tang[kLanes], bitang[kLanes];
    float rot_c[kLanes], rot_s[kLanes];  // per-pixel rotation of the pattern, as cos/sin
    alignas(64) int ao_valid[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      ao_valid[l] = valid[l] && surf[l].hit ? -1 : 0;
      if (ao_valid[l]) {
        tangent_frame(surf[l].n, tang[l], bitang[l]);
        const float rot =
            2.0f * kPi * pixel_noise(px[l] * 4.0f + subsample, py[l] * 4.0f + subsample * 7.0f);
        rot_c[l] = std::cos(rot);
        rot_s[l] = std::sin(rot);
      }
    }
    for (int j = 0; j < f.ao_samples; ++j) {
      alignas(64) RTCRay8 r = empty_packet();
      alignas(64) int v[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        v[l] = ao_valid[l];
        if (!v[l]) continue;
        // Sample j's azimuth phi_j plus the pixel's rotation, by the angle-addition formulas
        // (one sincos per pixel instead of one per ray).
        const AoSample& h = f.ao_pattern[j];
        const float c = h.cos_phi * rot_c[l] - h.sin_phi * rot_s[l];
        const float sn = h.sin_phi * rot_c[l] + h.cos_phi * rot_s[l];
        const Eigen::Vector3f d = (h.r * c) * tang[l] + (h.r * sn) * bitang[l] + h.z * surf[l].n;
        const Eigen::Vector3f o = surf[l].p + 2e-3f * surf[l].n;
        r.org_x[l] = o.x(), r.org_y[l] = o.y(), r.org_z[l] = o.z();
        r.dir_x[l] = d.x(), r.dir_y[l] = d.y(), r.dir_z[l] = d.z();
        r.tnear[l] = 0.0f, r.tfar[l] = f.ao_radius, r.time[l] = 0.0f;
        r.mask[l] = 0xFFFFFFFFu, r.id[l] = 0, r.flags[l] = 0;
      }
      RTCIntersectContext actx;
      rtcInitIntersectContext(&actx);
      rtcOccluded8(v, f.traced.scene.get(), &actx, &r);
      for (int l = 0; l < kLanes; ++l)
        if (v[l] && r.tfar[l] >= 0.0f) unoccluded[l] += 1.0f;
    }
    for (int l = 0; l < kLanes; ++l)
      if (ao_valid[l]) ao[l] = 0.25f + 0.75f * unoccluded[l] / float(f.ao_samples);
  }

  // Step: compose.
  for (int l = 0; l < kLanes; ++l) {
    if (!valid[l]) continue;
    const Surface& s = surf[l];
    const Eigen::Vector3f d(rh.ray.dir_x[l], rh.ray.dir_y[l], rh.ray.dir_z[l]);
    if (!s.hit) {
      if (f.transparent) {
        color[l] = Eigen::Vector3f::Zero();
        coverage[l] = 0.0f;
      } else {
        color[l] = f.scene.background.kind == BackgroundKind::Solid
                       ? f.solid_bg
                       : sky_radiance(f.rig, d.normalized());
        coverage[l] = 1.0f;
      }
      continue;
    }
    Eigen::Vector3f c = shade_surface(f.rig, s.albedo, s.n, sun_vis[l], ao[l]);
    if (f.edges && s.pixel_class < kNumSemanticClasses + 4) c *= edge_factor(f, s);
    if (f.scene.background.kind == BackgroundKind::Sky && !f.ortho) c = apply_haze(c, s.t);
    color[l] = c;
    coverage[l] = 1.0f;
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

  RenderOutput render(const RenderScene& scene, const Camera& camera) override {
    const auto t0 = std::chrono::steady_clock::now();
    camera.validate();
    const bool bev = scene.quality.fast_bev && is_top_down(camera);
    const SceneGeometry geom = build_scene_geometry(scene, /*voxel_mesh=*/!bev);
    RenderOutput out;
    if (bev) {
      out = render_bev(scene, geom, camera);
    } else {
      const embree::TracedScene traced = embree::build_traced_scene(device_.get(), geom);
      out = trace(scene, geom, traced, camera);
    }
    out.milliseconds =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

 private:
  RenderOutput trace(const RenderScene& scene, const SceneGeometry& geom,
                     const embree::TracedScene& traced, const Camera& cam) {
    RenderOutput out;
    const int W = cam.width, H = cam.height;
    out.color = ImageRGBA(W, H);
    if (scene.outputs.depth) out.depth = Buffer2D<float>(W, H, kInf);
    if (scene.outputs.class_id) out.class_id = Buffer2D<uint8_t>(W, H, kPixelBackground);

    Frame f(scene, geom, traced, cam);
    f.rig = make_light_rig(scene.light);
    f.ss = scene.quality.supersample;
    f.shadows = scene.light.shadows;
    f.ao = scene.quality.ambient_occlusion;
    f.ao_samples = scene.quality.ao_samples;
    f.ao_radius = scene.quality.ao_radius;
    f.ao_pattern = ao_samples(f.ao_samples);
    f.edges = scene.quality.voxel_edges;
    f.eye = cam.eye;
    f.fwd = cam.forward();
    f.right = cam.right();
    f.up = cam.true_up();
    f.ortho = cam.projection == ProjectionKind::Orthographic;
    f.tan_y = std::tan(cam.fov_y_deg * kPi / 360.0f);
    f.aspect = cam.aspect();
    f.half_h = 0.5f * cam.ortho_height;
    f.pixel_angle = f.ortho ? cam.ortho_height / float(H) : 2.0f * f.tan_y / float(H);
    f.out = &out;
    f.transparent = scene.background.kind == BackgroundKind::Transparent;
    f.ground_albedo = srgb_to_linear(scene.background.ground_color);
    f.solid_bg = srgb_to_linear(scene.background.color);
    // Sun disk samples: with supersampling each subsample sees a slightly different sun
    // direction (about 2.5 degrees wide), which turns hard shadow edges into soft penumbrae.
    const int nsub = f.ss * f.ss;
    const auto disk = hammersley(nsub);
    Eigen::Vector3f st, sb;
    tangent_frame(f.rig.sun_dir, st, sb);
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
      constexpr int kChunk = 8;  // blocks per grab, a row segment for coherence
      for (;;) {
        const int first = next.fetch_add(kChunk);
        if (first >= blocks) break;
        for (int b = first; b < std::min(blocks, first + kChunk); ++b)
          render_block(f, b % bx_count, b / bx_count);
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads_; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    return out;
  }

  static void render_block(const Frame& f, int bx, int by) {
    const int W = f.cam.width, H = f.cam.height;
    alignas(64) int valid[kLanes];
    float pxc[kLanes], pyc[kLanes];
    Eigen::Vector3f accum[kLanes];
    float cover[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const int x = bx * kBlockW + l % kBlockW, y = by * kBlockH + l / kBlockW;
      valid[l] = (x < W && y < H) ? -1 : 0;
      pxc[l] = float(x);
      pyc[l] = float(y);
      accum[l].setZero();
      cover[l] = 0.0f;
    }
    const int ss = f.ss;
    const bool centre_in_pattern = ss % 2 == 1;
    Surface centre[kLanes];
    Surface surf[kLanes];
    for (int sy = 0; sy < ss; ++sy)
      for (int sx = 0; sx < ss; ++sx) {
        alignas(64) RTCRayHit8 rh;
        float px[kLanes], py[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          px[l] = pxc[l] + (sx + 0.5f) / ss;
          py[l] = pyc[l] + (sy + 0.5f) / ss;
          fill_lane(f, rh, l, px[l], py[l]);
        }
        Eigen::Vector3f c[kLanes];
        float cov[kLanes];
        shade_packet(f, rh, valid, sy * ss + sx, px, py, c, cov, surf);
        for (int l = 0; l < kLanes; ++l) {
          if (!valid[l]) continue;
          accum[l] += c[l] * cov[l];
          cover[l] += cov[l];
        }
        if (centre_in_pattern && sx == ss / 2 && sy == ss / 2)
          std::copy(surf, surf + kLanes, centre);
      }
    const bool need_buffers = f.scene.outputs.depth || f.scene.outputs.class_id;
    if (need_buffers && !centre_in_pattern) {
      // Even supersampling has no sample at the pixel centre: trace one primary packet there.
      alignas(64) RTCRayHit8 rh;
      for (int l = 0; l < kLanes; ++l) fill_lane(f, rh, l, pxc[l] + 0.5f, pyc[l] + 0.5f);
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect8(valid, f.traced.scene.get(), &ctx, &rh);
      for (int l = 0; l < kLanes; ++l) centre[l] = valid[l] ? resolve(f, rh, l) : miss();
    }
    const float inv = 1.0f / float(ss * ss);
    for (int l = 0; l < kLanes; ++l) {
      if (!valid[l]) continue;
      const int x = int(pxc[l]), y = int(pyc[l]);
      uint8_t* o = f.out->color.at(x, y);
      const float a = cover[l] * inv;
      const Eigen::Vector3f c =
          cover[l] > 0.0f ? Eigen::Vector3f(accum[l] / cover[l]) : Eigen::Vector3f::Zero();
      o[0] = linear_to_srgb8(c.x());
      o[1] = linear_to_srgb8(c.y());
      o[2] = linear_to_srgb8(c.z());
      o[3] = uint8_t(std::lround(a * 255.0f));
      if (f.scene.outputs.class_id) f.out->class_id.at(x, y) = centre[l].pixel_class;
      if (f.scene.outputs.depth) {
        // View depth: distance along the forward axis (ortho rays start on the image plane).
        f.out->depth.at(x, y) = centre[l].depth;
      }
    }
  }

  static void fill_lane(const Frame& f, RTCRayHit8& rh, int l, float px, float py) {
    Eigen::Vector3f o, d;
    primary_ray(f, px, py, o, d);
    rh.ray.org_x[l] = o.x(), rh.ray.org_y[l] = o.y(), rh.ray.org_z[l] = o.z();
    rh.ray.dir_x[l] = d.x(), rh.ray.dir_y[l] = d.y(), rh.ray.dir_z[l] = d.z();
    rh.ray.tnear[l] = f.ortho ? 0.0f : f.cam.near_clip;
    rh.ray.tfar[l] = f.cam.far_clip;
    rh.ray.time[l] = 0.0f;
    rh.ray.mask[l] = 0xFFFFFFFFu;
    rh.ray.id[l] = 0;
    rh.ray.flags[l] = 0;
    rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
  }

  embree::DevicePtr device_;
  int threads_;
};

}  // namespace

std::unique_ptr<Renderer> create_embree_renderer() {
  return std::make_unique<EmbreeRenderer>();
}

}  // namespace occ
