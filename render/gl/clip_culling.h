// Which triangles a pass draws. llvmpipe vertex-shades, clips and bins every triangle it is
// given, and a chase camera sees well under half of the 80 m grid (the scissored shadow pass a
// part of the map), so each pass gets only the triangles that can reach its view. A triangle is
// dropped when its three vertices lie outside the same plane of the pass's clip box: it covers
// no pixel of the pass, so the image is unchanged (the order of the kept triangles is kept too).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render/gl/gl_geometry.h"

namespace occ::gl {

// A pass's visible box in normalised device coordinates: x in [x0, x1], y in [y0, y1] (a
// scissor's rectangle, or the whole viewport), z in [-1, 1].
struct ClipBox {
  float x0 = -1, x1 = 1, y0 = -1, y1 = 1;
};

class ClipCuller {
 public:
  // clip_from_world: the pass's view-projection (world -> clip space).
  ClipCuller(const std::vector<GlVertex>& vertices, const Eigen::Matrix4f& clip_from_world,
             const ClipBox& box = {});

  // Appends the triangles of indices[first, first + count) that are not culled to `out`;
  // returns how many indices it appended.
  uint32_t append_visible(const std::vector<uint32_t>& indices, uint32_t first, uint32_t count,
                          std::vector<uint32_t>& out) const;

 private:
  std::vector<uint8_t> outside_;  // per vertex: one bit per plane it lies beyond
};

}  // namespace occ::gl
