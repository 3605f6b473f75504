// Builds an Embree scene from the shared SceneGeometry: voxel triangles, the ego mesh, the
// trajectories as round linear curves (tubes) and their waypoint markers as spheres.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render/embree/embree_handles.h"
#include "render/scene_geometry.h"

namespace occ::embree {

// Geometry ids inside the scene (fixed, so a hit's geomID says what was hit).
enum GeomId : unsigned { kVoxels = 0, kEgo = 1, kTubes = 2, kMarkers = 3 };

struct TracedScene {
  ScenePtr scene;
  std::vector<Eigen::Vector3f> tube_colors;    // per curve segment
  std::vector<Eigen::Vector3f> marker_colors;  // per marker
};

TracedScene build_traced_scene(RTCDevice device, const SceneGeometry& geometry);

}  // namespace occ::embree
