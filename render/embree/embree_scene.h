// Builds the Embree scenes for the shared SceneGeometry, split in two on purpose:
//   solid   -- voxel triangles and the ego mesh (triangles only), traced by every ray;
//   overlay -- the trajectories as round linear curves (tubes) and their waypoint markers as
//              spheres, traced only by rays that cross its (small) bounding box.
// Curves or points in the same scene as the triangles made every primary packet ~1.7x slower
// (measured on the real Occ3D frame: 243 -> 143 ms per 1080p frame on one thread), although
// they cover a few hundred pixels.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render/embree/embree_handles.h"
#include "render/scene_geometry.h"

namespace occ::embree {

// Geometry ids (fixed, so a hit's geomID says what was hit; the two scenes use disjoint ids).
enum GeomId : unsigned { kVoxels = 0, kEgo = 1, kTubes = 2, kMarkers = 3 };

// Voxels and ego. Kept by the renderer between frames: identical triangles reuse the BVH.
struct SolidScene {
  ScenePtr scene;
  // What the BVH was built from, to recognise an unchanged mesh on the next frame.
  std::vector<Eigen::Vector3f> voxel_positions, ego_positions;
  std::vector<uint32_t> voxel_indices, ego_indices;

  // True when `g` has exactly the triangles this BVH was built from.
  bool matches(const SceneGeometry& g) const;
};
// Moves nothing out of `g`: the vertex data is copied into Embree buffers and into the key.
SolidScene build_solid_scene(RTCDevice device, const SceneGeometry& g);

struct OverlayScene {
  ScenePtr scene;                                  // null when there are no trajectories
  Eigen::Vector3f lower{0, 0, 0}, upper{0, 0, 0};  // bounds of every curve and marker
  std::vector<Eigen::Vector3f> tube_colors;        // per curve segment
  std::vector<Eigen::Vector3f> marker_colors;      // per marker
};
OverlayScene build_overlay_scene(RTCDevice device, const SceneGeometry& g);

}  // namespace occ::embree
