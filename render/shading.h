// The lighting model both backends use (the GL shaders mirror these formulas): a sun with
// shadows, a hemispherical sky light scaled by ambient occlusion, a procedural sky, distance
// haze, and a soft tone curve to sRGB. Colours are linear RGB in [0, 1].
#pragma once

#include <algorithm>
#include <cstdint>

#include <Eigen/Core>

#include "render/render_scene.h"
#include "scenes/classes.h"

namespace occ {

Eigen::Vector3f srgb_to_linear(Rgb c);
// Linear -> 8-bit sRGB with the tone curve applied (values above 1 roll off softly).
uint8_t linear_to_srgb8(float linear);

struct LightRig {
  Eigen::Vector3f sun_dir;       // unit vector towards the sun
  Eigen::Vector3f sun_color;     // radiance scale of direct light
  Eigen::Vector3f sky_color;     // ambient from above
  Eigen::Vector3f bounce_color;  // ambient from below (ground bounce)
};
LightRig make_light_rig(const LightOptions& light);

// Shaded colour of a surface point: `sun_visibility` in [0, 1] (shadow), `ao` in [0, 1].
inline Eigen::Vector3f shade_surface(const LightRig& rig, const Eigen::Vector3f& albedo,
                                     const Eigen::Vector3f& normal, float sun_visibility,
                                     float ao) {
  const float ndotl = std::max(0.0f, normal.dot(rig.sun_dir));
  const float hemi = 0.5f + 0.5f * normal.z();
  const Eigen::Vector3f ambient = (rig.sky_color * hemi + rig.bounce_color * (1.0f - hemi)) * ao;
  return albedo.cwiseProduct(rig.sun_color * (ndotl * sun_visibility) + ambient);
}

// Sky radiance seen along unit direction `dir` (zenith blue to a pale horizon, sun glow).
Eigen::Vector3f sky_radiance(const LightRig& rig, const Eigen::Vector3f& dir);

// Aerial perspective: blends a surface colour towards the horizon colour with distance.
Eigen::Vector3f apply_haze(const Eigen::Vector3f& color, float distance_m);

}  // namespace occ
