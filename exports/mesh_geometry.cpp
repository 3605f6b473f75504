#include "exports/mesh_geometry.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace occ::detail {
namespace {

constexpr float kPi = 3.14159265358979f;

std::vector<Eigen::Vector3f> distinct_points(const std::vector<Eigen::Vector3f>& points) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    if (out.empty() || (p - out.back()).norm() > 1e-4f) out.push_back(p);
  }
  return out;
}

// Any unit vector perpendicular to `t`.
Eigen::Vector3f perpendicular(const Eigen::Vector3f& t) {
  Eigen::Vector3f helper =
      std::abs(t.z()) < 0.9f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX();
  return t.cross(helper).normalized();
}

void add_cap(IndexedMesh& m, const Eigen::Vector3f& centre, const Eigen::Vector3f& normal,
             const std::vector<Eigen::Vector3f>& ring, bool reverse) {
  // The cap has its own vertices: its normal is the axis, not the tube's radial normal.
  uint32_t c = uint32_t(m.positions.size());
  m.positions.push_back(centre);
  m.normals.push_back(normal);
  for (const auto& p : ring) {
    m.positions.push_back(p);
    m.normals.push_back(normal);
  }
  uint32_t n = uint32_t(ring.size());
  for (uint32_t s = 0; s < n; ++s) {
    uint32_t a = c + 1 + s, b = c + 1 + (s + 1) % n;
    if (reverse) std::swap(a, b);
    m.indices.insert(m.indices.end(), {c, a, b});
  }
}

}  // namespace

IndexedMesh tube_mesh(const std::vector<Eigen::Vector3f>& input, float radius, int sides) {
  IndexedMesh m;
  std::vector<Eigen::Vector3f> pts = distinct_points(input);
  sides = std::max(sides, 3);
  if (pts.size() < 2 || !(radius > 0)) return m;

  // Step 1: a tangent per point (averaged at interior points, so joints are mitred).
  size_t n = pts.size();
  std::vector<Eigen::Vector3f> tangent(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3f in = i > 0 ? (pts[i] - pts[i - 1]).normalized() : Eigen::Vector3f::Zero();
    Eigen::Vector3f out = i + 1 < n ? (pts[i + 1] - pts[i]).normalized() : Eigen::Vector3f::Zero();
    Eigen::Vector3f t = in + out;
    tangent[i] = t.norm() > 1e-6f ? t.normalized() : (out.norm() > 0 ? out : in);
  }

  // Step 2: rings of vertices with rotation-minimising frames (parallel transport of the normal).
  Eigen::Vector3f u = perpendicular(tangent[0]);
  std::vector<std::vector<Eigen::Vector3f>> rings(n);
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) {
      Eigen::Quaternionf q = Eigen::Quaternionf::FromTwoVectors(tangent[i - 1], tangent[i]);
      u = (q * u).normalized();
      u = (u - u.dot(tangent[i]) * tangent[i]).normalized();
    }
    Eigen::Vector3f v = tangent[i].cross(u);
    for (int s = 0; s < sides; ++s) {
      float a = 2 * kPi * float(s) / float(sides);
      Eigen::Vector3f dir = std::cos(a) * u + std::sin(a) * v;
      rings[i].push_back(pts[i] + radius * dir);
      m.positions.push_back(pts[i] + radius * dir);
      m.normals.push_back(dir);
    }
  }

  // Step 3: quads between consecutive rings, wound counter-clockwise seen from outside.
  for (size_t i = 0; i + 1 < n; ++i) {
    for (int s = 0; s < sides; ++s) {
      uint32_t a = uint32_t(i * sides + s), b = uint32_t(i * sides + (s + 1) % sides);
      uint32_t c = a + uint32_t(sides), d = b + uint32_t(sides);
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  }

  // Step 4: end caps facing away from the tube.
  add_cap(m, pts.front(), -tangent.front(), rings.front(), true);
  add_cap(m, pts.back(), tangent.back(), rings.back(), false);
  return m;
}

IndexedMesh polyline_mesh(const std::vector<Eigen::Vector3f>& input) {
  IndexedMesh m;
  m.lines = true;
  m.positions = distinct_points(input);
  if (m.positions.size() < 2) {
    m.positions.clear();
    return m;
  }
  for (uint32_t i = 0; i + 1 < m.positions.size(); ++i)
    m.indices.insert(m.indices.end(), {i, i + 1});
  return m;
}

IndexedMesh box_mesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  IndexedMesh m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      Eigen::Vector3f normal = Eigen::Vector3f::Zero();
      normal[axis] = side ? 1.0f : -1.0f;
      int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      uint32_t base = uint32_t(m.positions.size());
      for (int corner = 0; corner < 4; ++corner) {
        Eigen::Vector3f p;
        p[axis] = side ? hi[axis] : lo[axis];
        // Corners go counter-clockwise around +axis in the (a1, a2) plane.
        bool u = corner == 1 || corner == 2, v = corner >= 2;
        p[a1] = u ? hi[a1] : lo[a1];
        p[a2] = v ? hi[a2] : lo[a2];
        m.positions.push_back(p);
        m.normals.push_back(normal);
      }
      if (side)
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      else
        m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
  }
  return m;
}

}  // namespace occ::detail
