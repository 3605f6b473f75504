// 2D geometry for the world generator: arc-length polylines (lanes, sidewalks, routes), oriented
// boxes (agent footprints) and Bezier curves (curved roads, turns). All in the global map frame.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace occ::gen {

using Vec2 = Eigen::Vector2d;

constexpr double kPi = 3.14159265358979323846;

inline double wrap_angle(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}
inline Vec2 direction(double yaw) { return Vec2(std::cos(yaw), std::sin(yaw)); }
inline double heading_of(const Vec2& v) { return std::atan2(v.y(), v.x()); }
// Left normal of a direction (counter-clockwise by 90 degrees).
inline Vec2 left_normal(const Vec2& d) { return Vec2(-d.y(), d.x()); }

// Distance from p to segment [a, b]; `t` receives the clamped segment parameter in [0, 1].
double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b, double* t = nullptr);

// Cubic Bezier from p0 to p3 with control points p1, p2, sampled at n + 1 points.
std::vector<Vec2> cubic_bezier(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& p3,
                               int n);

// A polyline parametrised by arc length.
class Polyline {
 public:
  Polyline() = default;
  explicit Polyline(std::vector<Vec2> points);

  void append(const Vec2& p);  // ignores points closer than 1 cm to the last one
  void append(const std::vector<Vec2>& points);

  bool empty() const { return pts_.size() < 2; }
  double length() const { return cum_.empty() ? 0.0 : cum_.back(); }
  const std::vector<Vec2>& points() const { return pts_; }
  const std::vector<double>& cumulative() const { return cum_; }  // arc length at each point

  Vec2 point_at(double s) const;      // clamped to [0, length]
  double heading_at(double s) const;  // direction of the segment containing s
  // Signed curvature (1/m, positive = turning left) estimated over a window of +-`window` m.
  double curvature_at(double s, double window = 2.0) const;
  // Sub-polyline between arc lengths [s0, s1].
  Polyline slice(double s0, double s1) const;
  // Offset to the left by `d` metres (negative = right), normals averaged at the vertices.
  Polyline offset(double d) const;
  Polyline reversed() const;

 private:
  size_t segment_of(double s) const;
  std::vector<Vec2> pts_;
  std::vector<double> cum_;
};

// An oriented rectangle in the plane: centre, heading, half extents along and across heading.
struct OrientedBox {
  Vec2 center = Vec2::Zero();
  double yaw = 0;
  double half_length = 0.5, half_width = 0.5;

  bool contains(const Vec2& p, double margin = 0) const {
    const Vec2 d = p - center;
    const double c = std::cos(yaw), s = std::sin(yaw);
    return std::abs(d.x() * c + d.y() * s) <= half_length + margin &&
           std::abs(-d.x() * s + d.y() * c) <= half_width + margin;
  }
  double bounding_radius() const { return std::hypot(half_length, half_width); }
  // Separating-axis test; `margin` grows both boxes.
  bool overlaps(const OrientedBox& o, double margin = 0) const;
  std::vector<Vec2> corners() const;
};

}  // namespace occ::gen
