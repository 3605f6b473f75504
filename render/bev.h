// The exact top-down (BEV) path: each pixel centre maps to one voxel column and shows the
// topmost drawn voxel of that column, read from a per-column height map. No ray tracing, so a
// 1080x1080 frame takes a few milliseconds; the ego and trajectories are rasterised on top.
// Both backends use it for top-down orthographic cameras (see is_top_down()).
#pragma once

#include <optional>

#include <Eigen/Core>

#include "render/camera.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"

namespace occ {

// The voxel column (i, j) under the centre of pixel (px, py) of a top-down camera, or nullopt
// when the pixel centre lies outside the grid. Exact: the same arithmetic the BEV path and the
// ray tracer use for that pixel's centre ray.
std::optional<Eigen::Vector2i> bev_pixel_column(const Camera& camera, const GridSpec& spec, int px,
                                                int py);

// Renders `geometry` (built from `scene`) through a top-down camera. Throws occ::Error when the
// camera is not top-down.
RenderOutput render_bev(const RenderScene& scene, const SceneGeometry& geometry,
                        const Camera& camera);

}  // namespace occ
