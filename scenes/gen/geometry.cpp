#include "scenes/gen/geometry.h"

#include <algorithm>

namespace occ::gen {

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b, double* t) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double u = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  if (t) *t = u;
  return (p - (a + u * ab)).norm();
}

std::vector<Vec2> cubic_bezier(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& p3,
                               int n) {
  std::vector<Vec2> out;
  out.reserve(size_t(n) + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n, u = 1 - t;
    out.push_back(u * u * u * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 + t * t * t * p3);
  }
  return out;
}

Polyline::Polyline(std::vector<Vec2> points) { append(points); }

void Polyline::append(const Vec2& p) {
  if (pts_.empty()) {
    pts_.push_back(p);
    cum_.push_back(0.0);
    return;
  }
  const double d = (p - pts_.back()).norm();
  if (d < 0.01) return;
  pts_.push_back(p);
  cum_.push_back(cum_.back() + d);
}

void Polyline::append(const std::vector<Vec2>& points) {
  for (const Vec2& p : points) append(p);
}

size_t Polyline::segment_of(double s) const {
  // Index i of the segment [i, i + 1] containing s.
  auto it = std::upper_bound(cum_.begin(), cum_.end(), s);
  size_t i = size_t(std::max<std::ptrdiff_t>(0, (it - cum_.begin()) - 1));
  return std::min(i, pts_.size() - 2);
}

Vec2 Polyline::point_at(double s) const {
  if (pts_.size() == 1) return pts_[0];
  s = std::clamp(s, 0.0, length());
  const size_t i = segment_of(s);
  const double seg = cum_[i + 1] - cum_[i];
  const double u = seg > 0 ? (s - cum_[i]) / seg : 0.0;
  return pts_[i] + u * (pts_[i + 1] - pts_[i]);
}

double Polyline::heading_at(double s) const {
  if (pts_.size() < 2) return 0.0;
  s = std::clamp(s, 0.0, length());
  const size_t i = segment_of(s);
  return heading_of(pts_[i + 1] - pts_[i]);
}

double Polyline::curvature_at(double s, double window) const {
  const double s0 = std::max(0.0, s - window), s1 = std::min(length(), s + window);
  if (s1 - s0 < 1e-3) return 0.0;
  return wrap_angle(heading_at(s1) - heading_at(s0)) / (s1 - s0);
}

Polyline Polyline::slice(double s0, double s1) const {
  Polyline out;
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, s0, length());
  out.append(point_at(s0));
  for (size_t i = 0; i < pts_.size(); ++i)
    if (cum_[i] > s0 && cum_[i] < s1) out.append(pts_[i]);
  out.append(point_at(s1));
  return out;
}

Polyline Polyline::offset(double d) const {
  std::vector<Vec2> out;
  const size_t n = pts_.size();
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    Vec2 dir = Vec2::Zero();
    if (i > 0) dir += (pts_[i] - pts_[i - 1]).normalized();
    if (i + 1 < n) dir += (pts_[i + 1] - pts_[i]).normalized();
    if (dir.squaredNorm() < 1e-12) dir = Vec2(1, 0);
    dir.normalize();
    out.push_back(pts_[i] + d * left_normal(dir));
  }
  return Polyline(std::move(out));
}

Polyline Polyline::reversed() const {
  std::vector<Vec2> r(pts_.rbegin(), pts_.rend());
  return Polyline(std::move(r));
}

std::vector<Vec2> OrientedBox::corners() const {
  const Vec2 f = direction(yaw) * half_length, l = left_normal(direction(yaw)) * half_width;
  return {center + f + l, center + f - l, center - f - l, center - f + l};
}

bool OrientedBox::overlaps(const OrientedBox& o, double margin) const {
  const double r = bounding_radius() + o.bounding_radius() + 2 * margin;
  if ((center - o.center).squaredNorm() > r * r) return false;
  const OrientedBox* boxes[2] = {this, &o};
  for (const OrientedBox* b : boxes) {
    for (int axis = 0; axis < 2; ++axis) {
      const Vec2 n = axis == 0 ? direction(b->yaw) : left_normal(direction(b->yaw));
      auto project = [&](const OrientedBox& x) {
        const double c = x.center.dot(n);
        const double e = std::abs(direction(x.yaw).dot(n)) * (x.half_length + margin) +
                         std::abs(left_normal(direction(x.yaw)).dot(n)) * (x.half_width + margin);
        return std::pair<double, double>(c - e, c + e);
      };
      const auto [a0, a1] = project(*this);
      const auto [b0, b1] = project(o);
      if (a1 < b0 || b1 < a0) return false;
    }
  }
  return true;
}

}  // namespace occ::gen
