// The id pass: pixel class and view depth of every surface, single-sampled at pixel centres
// like the ray tracer's primary rays. Also the depth pre-pass of the colour pass (lit_vs.glsl
// computes gl_Position identically).
layout(location = 0) in vec3 a_position;
layout(location = 3) in uint a_label;  // bits 8-15: pixel class

uniform mat4 u_view_projection;
uniform vec3 u_eye;
uniform vec3 u_forward;

invariant gl_Position;
out float v_view_depth;
flat out uint v_class;

void main() {
  v_view_depth = dot(a_position - u_eye, u_forward);
  v_class = (a_label >> 8) & 0xFFu;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
