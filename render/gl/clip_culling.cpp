#include "render/gl/clip_culling.h"

namespace occ::gl {

ClipCuller::ClipCuller(const std::vector<GlVertex>& vertices, const Eigen::Matrix4f& clip_from_world,
                       const ClipBox& box)
    : outside_(vertices.size()) {
  // Planes are pushed out by a hair, so that a vertex on a plane (or one float rounding away
  // from it) is never counted outside: culling must only drop what GL would draw nothing of.
  constexpr float kSlack = 1e-4f;
  const float x0 = box.x0 - kSlack, x1 = box.x1 + kSlack;
  const float y0 = box.y0 - kSlack, y1 = box.y1 + kSlack;
  const float z0 = -1 - kSlack, z1 = 1 + kSlack;
  for (size_t i = 0; i < vertices.size(); ++i) {
    const float* p = vertices[i].position;
    const Eigen::Vector4f c = clip_from_world * Eigen::Vector4f(p[0], p[1], p[2], 1.0f);
    const float w = c.w();
    // Homogeneous half-spaces (x < x0 w, ...): linear in the point, so they are right for
    // vertices behind the eye (w < 0) too.
    outside_[i] = uint8_t((c.x() < x0 * w) | (c.x() > x1 * w) << 1 | (c.y() < y0 * w) << 2 |
                          (c.y() > y1 * w) << 3 | (c.z() < z0 * w) << 4 | (c.z() > z1 * w) << 5);
  }
}

uint32_t ClipCuller::append_visible(const std::vector<uint32_t>& indices, uint32_t first,
                                    uint32_t count, std::vector<uint32_t>& out) const {
  const size_t start = out.size();
  out.resize(start + count);
  uint32_t* dst = out.data() + start;
  const uint32_t* src = indices.data() + first;
  for (uint32_t t = 0; t + 3 <= count; t += 3) {
    const uint32_t a = src[t], b = src[t + 1], c = src[t + 2];
    dst[0] = a;
    dst[1] = b;
    dst[2] = c;
    dst += (outside_[a] & outside_[b] & outside_[c]) == 0 ? 3 : 0;  // branch-free compaction
  }
  const uint32_t appended = uint32_t(dst - (out.data() + start));
  out.resize(start + appended);
  return appended;
}

}  // namespace occ::gl
