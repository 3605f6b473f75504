// Lighting shared by the lit programs. Mirrors render/shading.h and render/shading.cpp (the
// Embree backend evaluates the same formulas in C++): keep the two in step.

uniform vec3 u_sun_dir;       // unit vector towards the sun
uniform vec3 u_sun_color;
uniform vec3 u_sky_color;     // ambient from above
uniform vec3 u_bounce_color;  // ambient from below

// Shadow map: u_light_matrix maps world points to [0,1]^3 shadow-map coordinates.
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_light_matrix;
uniform float u_shadow_texel;         // one shadow-map texel in uv units
uniform float u_shadow_normal_offset; // metres along the normal before the look-up (acne)

// shade_surface = albedo * (sun_light * sun_visibility + ambient_light * ao).
void sun_and_sky_light(vec3 normal, out vec3 sun_light, out vec3 ambient_light) {
  float ndotl = max(0.0, dot(normal, u_sun_dir));
  float hemi = 0.5 + 0.5 * normal.z;
  sun_light = u_sun_color * ndotl;
  ambient_light = u_sky_color * hemi + u_bounce_color * (1.0 - hemi);
}

vec3 shade_surface(vec3 albedo, vec3 normal, float sun_visibility, float ao) {
  float ndotl = max(0.0, dot(normal, u_sun_dir));
  float hemi = 0.5 + 0.5 * normal.z;
  vec3 ambient = (u_sky_color * hemi + u_bounce_color * (1.0 - hemi)) * ao;
  return albedo * (u_sun_color * (ndotl * sun_visibility) + ambient);
}

vec3 sky_radiance(vec3 dir) {
  const vec3 zenith = vec3(0.16, 0.36, 0.72);
  const vec3 horizon = vec3(0.70, 0.80, 0.90);
  float t = sqrt(max(0.0, dir.z));
  vec3 sky = horizon * (1.0 - t) + zenith * t;
  // Sun glow c^12 by squaring (llvmpipe's pow is an exp2/log2 pair of polynomials per lane)
  // and the small disk.
  float c = max(0.0, dot(dir, u_sun_dir));
  float c2 = c * c, c4 = c2 * c2;
  sky += vec3(1.0, 0.9, 0.7) * (0.35 * (c4 * c4 * c4) + (c > 0.9995 ? 2.0 : 0.0));
  return sky;
}

vec3 apply_haze(vec3 color, float distance_m) {
  float k = 1.0 - exp(-distance_m * 0.0015);  // as render/shading.cpp apply_haze
  return mix(color, vec3(0.70, 0.80, 0.90), k);
}

// Linear -> sRGB with the tone curve of linear_to_srgb8: identity to 0.8, then a shoulder that
// reaches 1 at 2.
vec3 tone_to_srgb(vec3 x) {
  x = clamp(x, 0.0, 2.0);
  vec3 t = (x - 0.8) / 1.2;
  vec3 shoulder = 0.8 + 0.2 * (1.0 - (1.0 - t) * (1.0 - t));
  x = mix(x, shoulder, step(0.8, x));
  vec3 lo = 12.92 * x;
  // 1.055 x^(1/2.4) - 0.055 as a quartic in sqrt(x) (within 0.2/255 on [0.0031308, 1]): one
  // native square root per channel, where pow costs llvmpipe an exp2/log2 pair.
  vec3 r = sqrt(x);
  vec3 hi = -0.03699928 + r * (1.44782413 + r * (-0.94458718 + r * (0.84243875 + r * -0.30942634)));
  return clamp(mix(hi, lo, lessThan(x, vec3(0.0031308))), 0.0, 1.0);
}

// Fraction of the sun visible from `world`. SHADOW_TAPS (set by the renderer) picks the filter:
// 0 no shadows (no texture work at all: llvmpipe pays for samples in untaken branches), 1 one
// bilinear depth-compare tap (2x2 PCF), 4 four bilinear taps on a rotated grid (a 4x4-texel
// footprint, the quality setting), so shadow edges come out smooth instead of sawtooth.
#ifndef SHADOW_TAPS
#define SHADOW_TAPS 4
#endif
// The shadow-map coordinates of a surface point, offset along its normal against acne. Affine
// in the point, so lit_vs.glsl computes it per vertex and the interpolation is exact for flat
// faces (one matrix product per vertex instead of per pixel).
vec3 shadow_coord(vec3 world, vec3 normal) {
  return (u_light_matrix * vec4(world + normal * u_shadow_normal_offset, 1.0)).xyz;
}

// `s`: shadow_coord of the shaded point.
float sun_visibility(vec3 s) {
#if SHADOW_TAPS == 0
  return 1.0;
#else
  // Outside the map's depth range: nothing there casts (the border colour covers x and y).
  if (s.z > 1.0) return 1.0;
#if SHADOW_TAPS == 1
  return texture(u_shadow_map, s);
#else
  const vec2 taps[4] = vec2[4](vec2(-0.5, -1.5), vec2(1.5, -0.5), vec2(0.5, 1.5), vec2(-1.5, 0.5));
  float lit = 0.0;
  for (int i = 0; i < 4; ++i)
    lit += texture(u_shadow_map, vec3(s.xy + taps[i] * u_shadow_texel, s.z));
  return lit * 0.25;
#endif
#endif
}
