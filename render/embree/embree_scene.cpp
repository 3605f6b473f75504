#include "render/embree/embree_scene.h"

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
  for (size_t i = 0; i < positions.size(); ++i) {
    v[3 * i + 0] = positions[i].x();
    v[3 * i + 1] = positions[i].y();
    v[3 * i + 2] = positions[i].z();
  }
  std::copy(indices.begin(), indices.end(), ix);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene, geom, id);
  rtcReleaseGeometry(geom);
}

}  // namespace

TracedScene build_traced_scene(RTCDevice device, const SceneGeometry& g) {
  TracedScene out;
  out.scene.reset(rtcNewScene(device));
  check(device, "creating a scene");
  RTCScene scene = out.scene.get();
  // Interactive-style build: the BVH is rebuilt every frame, so build speed matters most.
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);

  if (!g.voxels.empty())
    attach_triangles(device, scene, kVoxels, g.voxels.positions, g.voxels.indices);
  if (!g.ego.indices.empty()) attach_triangles(device, scene, kEgo, g.ego.positions, g.ego.indices);

  size_t segments = 0, markers = 0;
  for (const auto& tr : g.trajectories) {
    segments += tr.segments.size();
    markers += tr.markers.size();
  }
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
        out.marker_colors.push_back(tr.color);
        ++m;
      }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene, geom, kMarkers);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene);
  check(device, "building the BVH");
  return out;
}

}  // namespace occ::embree
