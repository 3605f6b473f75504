// The procedural sky (render/shading.h sky_radiance) along each pixel's primary ray, or a solid
// background colour.
uniform int u_solid;
uniform vec3 u_background_srgb;

in vec4 v_near_point;
in vec4 v_far_point;
layout(location = 0) out vec4 o_color;

void main() {
  if (u_solid == 1) {
    o_color = vec4(u_background_srgb, 1.0);
    return;
  }
  vec3 dir = normalize(v_far_point.xyz / v_far_point.w - v_near_point.xyz / v_near_point.w);
  o_color = vec4(tone_to_srgb(sky_radiance(dir)), 1.0);
}
