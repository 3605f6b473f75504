// Sample patterns and per-frame tables of the Embree backend (private to render/embree/):
// Hammersley points, the per-pixel pattern rotation, cosine-weighted AO directions, tangent
// frames, and apply_haze() tabulated over distance.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render/shading.h"

namespace occ::embree {

constexpr float kPi = 3.14159265358979f;

// floor() without a libm call (SSE2 has no rounding instruction); exact for |x| < 2^31.
inline float fast_floor(float x) {
  const float t = float(int(x));
  return t > x ? t - 1.0f : t;
}

// Low-discrepancy points in [0,1)^2 (Hammersley) for AO and sun-disk samples.
inline std::vector<Eigen::Vector2f> hammersley(int n) {
  std::vector<Eigen::Vector2f> pts(n);
  for (int i = 0; i < n; ++i) {
    uint32_t b = uint32_t(i);
    b = (b << 16u) | (b >> 16u);
    b = ((b & 0x55555555u) << 1u) | ((b & 0xAAAAAAAAu) >> 1u);
    b = ((b & 0x33333333u) << 2u) | ((b & 0xCCCCCCCCu) >> 2u);
    b = ((b & 0x0F0F0F0Fu) << 4u) | ((b & 0xF0F0F0F0u) >> 4u);
    b = ((b & 0x00FF00FFu) << 8u) | ((b & 0xFF00FF00u) >> 8u);
    pts[i] = Eigen::Vector2f((i + 0.5f) / n, float(b) * 2.3283064e-10f);
  }
  return pts;
}

// Per-pixel rotation of the sample pattern (interleaved gradient noise): structured noise
// that supersampling averages out quickly, deterministic so golden images are stable.
// Arguments are >= 0, where x - floor(x) equals fmod(x, 1) exactly.
inline float pixel_noise(float x, float y) {
  const float a = 0.06711056f * x + 0.00583715f * y;
  const float f = 52.9829189f * (a - fast_floor(a));
  return f - fast_floor(f);
}

// Orthonormal t, b with (t, b, n) right-handed, continuous except at n.z = -1 (Duff et al.).
inline void tangent_frame(const Eigen::Vector3f& n, Eigen::Vector3f& t, Eigen::Vector3f& b) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float bb = n.x() * n.y() * a;
  t = Eigen::Vector3f(1.0f + sign * n.x() * n.x() * a, sign * bb, -sign * n.x());
  b = Eigen::Vector3f(bb, sign + n.y() * n.y() * a, -n.y());
}

// One cosine-weighted hemisphere direction in the local frame: radius r = sqrt(u) in the tangent
// plane at azimuth phi, height z = sqrt(1 - u).
struct AoSample {
  float r, z, cos_phi, sin_phi;
};

inline std::vector<AoSample> ao_samples(int n) {
  std::vector<AoSample> out;
  for (const auto& h : hammersley(n)) {
    const float phi = 2.0f * kPi * h.y();
    out.push_back(
        {std::sqrt(h.x()), std::sqrt(std::max(0.0f, 1.0f - h.x())), std::cos(phi), std::sin(phi)});
  }
  return out;
}

// apply_haze() tabulated over distance: it is affine in the colour, c * keep(d) + add(d), so two
// evaluations per entry give the exact shared formula at the table points, linear between them
// (4 m apart: < 1e-5 off the exact exponential, far below one 8-bit step). Saves an expf per
// hit pixel; distances past the table use the formula itself.
class HazeTable {
 public:
  static constexpr int kSize = 1024;
  static constexpr float kStep = 4.0f;  // metres

  void build() {
    for (int i = 0; i <= kSize; ++i) {
      const float d = kStep * float(i);
      const Eigen::Vector3f black = apply_haze(Eigen::Vector3f::Zero(), d);
      const Eigen::Vector3f white = apply_haze(Eigen::Vector3f::Ones(), d);
      keep_[i] = white.x() - black.x();
      add_[i] = black;
    }
  }
  Eigen::Vector3f apply(const Eigen::Vector3f& c, float distance_m) const {
    const float u = distance_m * (1.0f / kStep);
    if (!(u < float(kSize))) return apply_haze(c, distance_m);
    const int i = int(u);
    const float w = u - float(i);
    const float keep = keep_[i] + w * (keep_[i + 1] - keep_[i]);
    return c * keep + add_[i] + w * (add_[i + 1] - add_[i]);
  }

 private:
  float keep_[kSize + 1];
  Eigen::Vector3f add_[kSize + 1];
};

}  // namespace occ::embree
