// One triangle covering the screen at the far plane (depth 1 with depth clamping), drawn after
// everything else so the depth test leaves only uncovered pixels to shade.
uniform mat4 u_inverse_view_projection;

// The pixel's ray as homogeneous points on the near and far planes: linear in the window
// position, so interpolating them is exact and the fragment shader needs no matrix products.
out vec4 v_near_point;
out vec4 v_far_point;

void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
  v_near_point = u_inverse_view_projection * vec4(p, -1.0, 1.0);
  v_far_point = u_inverse_view_projection * vec4(p, 1.0, 1.0);
  gl_Position = vec4(p, 1.0, 1.0);
}
