// Lit meshes (voxels, ground, ego vehicle, trajectories). The id pre-pass (id_vs.glsl) must
// produce bit-identical depth, hence `invariant` and the same expression for gl_Position.
//
// Two forms, picked by the renderer per draw (defines from gl_renderer.cpp):
// - FACE_PLANE 1: axis-aligned flat faces (voxels, ground). Everything that is constant on the
//   face travels as flat varyings (lit and ambient colour, the plane's frame, the shadow-map
//   coordinates' plane equation); only the two in-plane voxel coordinates are interpolated and
//   the fragment shader rebuilds the world point and the shadow-map point from them (affine, so
//   exact). llvmpipe pays per interpolated component per pixel, flat ones cost nothing there.
// - FACE_PLANE 0: curved meshes (tubes, car): Gouraud lighting terms, shadow-map coordinates and
//   position interpolated.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_albedo;  // linear RGB
layout(location = 3) in uint a_label;   // bits 0-7 material, 8-15 pixel class, 16 stripes, 17 edges

uniform mat4 u_view_projection;
uniform vec3 u_eye;

invariant gl_Position;

#if FACE_PLANE
uniform vec3 u_grid_origin;
uniform float u_voxel_size;
uniform vec3 u_albedo2[64];  // second stripe colour of patterned materials

out vec2 v_uv;               // position in voxel units along the plane's two axes
flat out vec3 v_rel_origin;  // world point at uv = 0 minus the eye
flat out vec3 v_axis_u;      // world metres per unit of u / v
flat out vec3 v_axis_v;
flat out vec3 v_sun_color;   // albedo * sun radiance * n.l (before shadowing)
flat out vec3 v_ambient_color;
#if STRIPES
flat out vec3 v_sun_color2;  // the same for the second stripe colour
flat out vec3 v_ambient_color2;
flat out vec3 v_stripe;      // stripe phase: (x + y + z) / 0.35 = dot(world, 1) / 0.35 as s0 + u s1 + v s2
#endif
#if SHADOW_TAPS > 0
flat out vec3 v_shadow_origin;  // shadow_coord at uv = 0, and its change per unit of u / v
flat out vec3 v_shadow_u;
flat out vec3 v_shadow_v;
#endif

void main() {
  vec3 n = a_normal;
  vec3 an = abs(n);
  // The face's two in-plane axes, in voxel units.
  vec3 eu = an.x > 0.5 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
  vec3 ev = an.z > 0.5 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0);
  vec3 g = (a_position - u_grid_origin) / u_voxel_size;
  v_uv = vec2(dot(g, eu), dot(g, ev));
  v_axis_u = eu * u_voxel_size;
  v_axis_v = ev * u_voxel_size;
  vec3 origin = a_position - v_uv.x * v_axis_u - v_uv.y * v_axis_v;
  v_rel_origin = origin - u_eye;

  vec3 sun_light, ambient_light;
  sun_and_sky_light(n, sun_light, ambient_light);
  v_sun_color = a_albedo * sun_light;
  v_ambient_color = a_albedo * ambient_light;
#if STRIPES
  vec3 albedo2 = u_albedo2[int(a_label & 0xFFu)];
  v_sun_color2 = albedo2 * sun_light;
  v_ambient_color2 = albedo2 * ambient_light;
  v_stripe = vec3(origin.x + origin.y + origin.z, v_axis_u.x + v_axis_u.y + v_axis_u.z,
                  v_axis_v.x + v_axis_v.y + v_axis_v.z) / 0.35;
#endif
#if SHADOW_TAPS > 0
  v_shadow_origin = shadow_coord(origin, n);
  v_shadow_u = mat3(u_light_matrix) * v_axis_u;
  v_shadow_v = mat3(u_light_matrix) * v_axis_v;
#endif
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}

#else  // curved meshes

out vec3 v_rel;            // world position minus the eye
out vec3 v_sun_color;      // albedo * sun radiance * n.l, before shadowing
out vec3 v_ambient_color;  // albedo * hemispherical sky light
#if SHADOW_TAPS > 0
out vec3 v_shadow_coord;   // shadow_coord of the front side (back faces get no sun)
#endif

void main() {
  v_rel = a_position - u_eye;
  // shade_surface's terms per vertex (Gouraud): tubes and the car are smooth and small.
  vec3 sun_light, ambient_light;
  sun_and_sky_light(normalize(a_normal), sun_light, ambient_light);
  v_sun_color = a_albedo * sun_light;
  v_ambient_color = a_albedo * ambient_light;
#if SHADOW_TAPS > 0
  v_shadow_coord = shadow_coord(a_position, a_normal);
#endif
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
#endif
