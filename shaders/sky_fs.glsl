// The procedural sky (render/shading.h sky_radiance) along each pixel's primary ray, or a solid
// background colour.
uniform mat4 u_inverse_view_projection;
uniform int u_solid;
uniform vec3 u_background_srgb;

in vec2 v_ndc;
layout(location = 0) out vec4 o_color;

void main() {
  if (u_solid == 1) {
    o_color = vec4(u_background_srgb, 1.0);
    return;
  }
  vec4 near_point = u_inverse_view_projection * vec4(v_ndc, -1.0, 1.0);
  vec4 far_point = u_inverse_view_projection * vec4(v_ndc, 1.0, 1.0);
  vec3 dir = normalize(far_point.xyz / far_point.w - near_point.xyz / near_point.w);
  o_color = vec4(tone_to_srgb(sky_radiance(dir)), 1.0);
}
