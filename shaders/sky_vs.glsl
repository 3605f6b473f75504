// The background at the far plane (depth 1 with depth clamping), drawn after everything else
// so the depth test leaves only uncovered pixels to shade.
uniform mat4 u_inverse_view_projection;
// The screen region where nothing may cover the background, in NDC, a convex polygon drawn as a
// triangle fan (the renderer clips the screen to the sky side of the horizon).
uniform vec2 u_polygon[5];

// The pixel's ray direction, unnormalised: far-plane point minus near-plane point. For a
// perspective camera it is (far - near) (forward + x right + y up) in window units x, y, and
// for an orthographic one (far - near) forward: linear in the window position either way, so
// interpolating three components across the triangle is exact.
out vec3 v_ray;

void main() {
  vec2 p = u_polygon[gl_VertexID];
  vec4 near_point = u_inverse_view_projection * vec4(p, -1.0, 1.0);
  vec4 far_point = u_inverse_view_projection * vec4(p, 1.0, 1.0);
  v_ray = far_point.xyz / far_point.w - near_point.xyz / near_point.w;
  gl_Position = vec4(p, 1.0, 1.0);
}
