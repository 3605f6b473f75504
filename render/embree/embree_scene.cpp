#include "render/embree/embree_scene.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace occ::embree {
namespace {

// Attaches a triangle geometry with its own copy of the vertices (Embree reads 16 bytes past the
// last float3, so the buffers are allocated by Embree rather than shared with Eigen's 12-byte
// vectors).
void attach_triangles(RTCDevice device, RTCScene scene, unsigned id,
                      const std::vector<Eigen::Vector3f>& positions,
                      const std::vector<uint32_t>& indices) {
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
  auto* ix = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), indices.size() / 3));
  check(device, "allocating triangle buffers");
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "packed float3 expected");
  std::memcpy(v, positions.data(), positions.size() * sizeof(Eigen::Vector3f));
  std::copy(indices.begin(), indices.end(), ix);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene, geom, id);
  rtcReleaseGeometry(geom);
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

}  // namespace

bool SolidScene::matches(const SceneGeometry& g) const {
  return scene && same_bytes(voxel_indices, g.voxels.indices) &&
         same_bytes(ego_indices, g.ego.indices) &&
         same_bytes(voxel_positions, g.voxels.positions) &&
         same_bytes(ego_positions, g.ego.positions);
}

SolidScene build_solid_scene(RTCDevice device, const SceneGeometry& g) {
  SolidScene out;
  out.scene.reset(rtcNewScene(device));
  check(device, "creating a scene");
  RTCScene scene = out.scene.get();
  // Fast SAH build: a full frame's ~60k triangles; the BVH is rebuilt whenever the mesh changes
  // (every frame of a forecast video), and higher qualities traced no faster here.
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);
  if (!g.voxels.empty())
    attach_triangles(device, scene, kVoxels, g.voxels.positions, g.voxels.indices);
  if (!g.ego.indices.empty()) attach_triangles(device, scene, kEgo, g.ego.positions, g.ego.indices);
  rtcCommitScene(scene);
  check(device, "building the BVH");
  out.voxel_positions = g.voxels.positions;
  out.voxel_indices = g.voxels.indices;
  out.ego_positions = g.ego.positions;
  out.ego_indices = g.ego.indices;
  return out;
}

OverlayScene build_overlay_scene(RTCDevice device, const SceneGeometry& g) {
  OverlayScene out;
  size_t segments = 0, markers = 0;
  for (const auto& tr : g.trajectories) {
    segments += tr.segments.size();
    markers += tr.markers.size();
  }
  if (segments == 0 && markers == 0) return out;
  out.scene.reset(rtcNewScene(device));
  check(device, "creating a scene");
  RTCScene scene = out.scene.get();
  out.lower = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  out.upper = -out.lower;
  auto grow = [&](const Eigen::Vector3f& p, float r) {
    out.lower = out.lower.cwiseMin(p - Eigen::Vector3f::Constant(r));
    out.upper = out.upper.cwiseMax(p + Eigen::Vector3f::Constant(r));
  };
  if (segments > 0) {
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 2 * segments));
    auto* ix = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, sizeof(uint32_t), segments));
    check(device, "allocating curve buffers");
    size_t s = 0;
    for (const auto& tr : g.trajectories)
      for (const auto& seg : tr.segments) {
        for (int e = 0; e < 2; ++e) {
          v[4 * (2 * s + e) + 0] = seg[e].x();
          v[4 * (2 * s + e) + 1] = seg[e].y();
          v[4 * (2 * s + e) + 2] = seg[e].z();
          v[4 * (2 * s + e) + 3] = tr.radius;
          grow(seg[e], tr.radius);
        }
        ix[s] = uint32_t(2 * s);
        out.tube_colors.push_back(tr.color);
        ++s;
      }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene, geom, kTubes);
    rtcReleaseGeometry(geom);
  }
  if (markers > 0) {
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), markers));
    check(device, "allocating marker buffers");
    size_t m = 0;
    for (const auto& tr : g.trajectories)
      for (const auto& p : tr.markers) {
        v[4 * m + 0] = p.x();
        v[4 * m + 1] = p.y();
        v[4 * m + 2] = p.z();
        v[4 * m + 3] = tr.marker_radius;
        grow(p, tr.marker_radius);
        out.marker_colors.push_back(tr.color);
        ++m;
      }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene, geom, kMarkers);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene);
  check(device, "building the overlay BVH");
  // A little slack so rays grazing the box edge are never culled by rounding.
  out.lower -= Eigen::Vector3f::Constant(1e-3f);
  out.upper += Eigen::Vector3f::Constant(1e-3f);
  return out;
}

}  // namespace occ::embree
