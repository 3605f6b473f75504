#include "render/shading.h"

#include <array>
#include <cmath>

namespace occ {
namespace {

constexpr float kPi = 3.14159265358979f;

// 4096-entry table over [0, 2) of the tone-mapped sRGB encoding; values past 2 clamp to white.
struct SrgbTable {
  static constexpr int kSize = 4096;
  static constexpr float kRange = 2.0f;
  std::array<uint8_t, kSize + 1> lut;
  SrgbTable() {
    for (int i = 0; i <= kSize; ++i) {
      float x = kRange * float(i) / float(kSize);
      // Identity up to 0.8, then a smooth shoulder that reaches 1 at x = 2: bright tops of
      // light classes keep some gradation instead of clipping flat.
      if (x > 0.8f) {
        const float t = (x - 0.8f) / 1.2f;  // 0..1
        x = 0.8f + 0.2f * (1.0f - (1.0f - t) * (1.0f - t));
      }
      const float s = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
      lut[i] = uint8_t(std::lround(std::clamp(s, 0.0f, 1.0f) * 255.0f));
    }
  }
};
// Built once at start-up (no lazy-init guard in the per-pixel path).
const SrgbTable kSrgbTable;

}  // namespace

Eigen::Vector3f srgb_to_linear(Rgb c) {
  auto f = [](uint8_t v) {
    const float s = v / 255.0f;
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
  };
  return {f(c.r), f(c.g), f(c.b)};
}

uint8_t linear_to_srgb8(float linear) {
  const auto& t = kSrgbTable;
  if (!(linear > 0.0f)) return 0;
  const int i = int(linear * (SrgbTable::kSize / SrgbTable::kRange) + 0.5f);
  return t.lut[std::min(i, SrgbTable::kSize)];
}

LightRig make_light_rig(const LightOptions& light) {
  LightRig rig;
  const float az = light.sun_azimuth_deg * kPi / 180.0f;
  const float el = light.sun_elevation_deg * kPi / 180.0f;
  rig.sun_dir =
      Eigen::Vector3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el))
          .normalized();
  // Warm sun, cool sky: the contrast between lit and shadowed faces reads as daylight.
  rig.sun_color = light.sun_intensity * Eigen::Vector3f(0.78f, 0.74f, 0.66f);
  rig.sky_color = light.ambient_intensity * Eigen::Vector3f(0.80f, 0.88f, 1.0f);
  rig.bounce_color = light.ambient_intensity * Eigen::Vector3f(0.42f, 0.40f, 0.38f);
  return rig;
}

Eigen::Vector3f sky_radiance(const LightRig& rig, const Eigen::Vector3f& dir) {
  const Eigen::Vector3f zenith(0.16f, 0.36f, 0.72f);
  const Eigen::Vector3f horizon(0.70f, 0.80f, 0.90f);
  const float up = std::max(0.0f, dir.z());
  const float t = std::sqrt(up);
  Eigen::Vector3f sky = horizon * (1.0f - t) + zenith * t;
  // Sun glow (c^12, by squaring) and a small disk; most directions skip both.
  const float c = dir.dot(rig.sun_dir);
  if (c > 0.3f) {
    const float c2 = c * c, c4 = c2 * c2, c12 = c4 * c4 * c4;
    float glow = 0.35f * c12;
    if (c > 0.9995f) glow += 2.0f;
    sky += Eigen::Vector3f(1.0f, 0.9f, 0.7f) * glow;
  }
  return sky;
}

Eigen::Vector3f apply_haze(const Eigen::Vector3f& color, float distance_m) {
  const float k = 1.0f - std::exp(-distance_m * 0.0015f);
  const Eigen::Vector3f haze(0.70f, 0.80f, 0.90f);
  return color * (1.0f - k) + haze * k;
}

}  // namespace occ
