// Sun + sky shading with shadow-mapped sun visibility, voxel edge lines and distance haze, the
// way the Embree backend shades a primary hit (render/embree/embree_renderer.cpp).
// Compile-time switches (gl_renderer.cpp builds one program per combination it draws with):
// llvmpipe executes both sides of every `if` under a lane mask, so a feature a draw does not
// need must be compiled out, not branched around.
//   FACE_PLANE   flat axis-aligned faces (see lit_vs.glsl), else curved meshes
//   SHADOW_TAPS  0 (no shadow look-up: shadows off, or faces turned away from the sun), 1, 4
//   EDGES        voxel edge lines;  STRIPES  striped materials;  HAZE  distance haze
uniform int u_orthographic;
uniform float u_pixel_angle;  // radians per pixel (perspective), metres per pixel (ortho)

layout(location = 0) out vec4 o_color;

#if FACE_PLANE
in vec2 v_uv;
flat in vec3 v_rel_origin;
flat in vec3 v_axis_u;
flat in vec3 v_axis_v;
flat in vec3 v_sun_color;
flat in vec3 v_ambient_color;
#if STRIPES
flat in vec3 v_sun_color2;
flat in vec3 v_ambient_color2;
flat in vec3 v_stripe;
#endif
#if SHADOW_TAPS > 0
flat in vec3 v_shadow_origin;
flat in vec3 v_shadow_u;
flat in vec3 v_shadow_v;
#endif

#if EDGES
uniform float u_voxel_size;
// Faint lines on voxel boundaries so greedy-merged faces still read as cubes; they fade out
// where a voxel covers only a few pixels so distant faces do not alias into moire.
float edge_factor(float distance_m) {
  float footprint = (u_orthographic == 1 ? u_pixel_angle : distance_m * u_pixel_angle) /
                    u_voxel_size;  // voxels per pixel
  float fade = clamp(1.6 - footprint * 4.0, 0.0, 1.0);
  // Distance to the nearest voxel boundary along the face's two axes.
  vec2 f = fract(v_uv);
  vec2 d = min(f, 1.0 - f);
  float dist = min(d.x, d.y);
  float w = max(0.035, 0.9 * footprint);
  return dist < w ? 1.0 - 0.22 * fade : 1.0;
}
#endif

void main() {
  vec3 sun_color = v_sun_color, ambient_color = v_ambient_color;
#if STRIPES
  float s = v_stripe.x + v_uv.x * v_stripe.y + v_uv.y * v_stripe.z;
  if (s - floor(s) < 0.5) {
    sun_color = v_sun_color2;
    ambient_color = v_ambient_color2;
  }
#endif
#if SHADOW_TAPS > 0
  float sun = sun_visibility(v_shadow_origin + v_uv.x * v_shadow_u + v_uv.y * v_shadow_v);
  vec3 c = sun_color * sun + ambient_color;
#else
  vec3 c = sun_color + ambient_color;
#endif
#if EDGES || HAZE
  float distance_m = length(v_rel_origin + v_uv.x * v_axis_u + v_uv.y * v_axis_v);
#endif
#if EDGES
  c *= edge_factor(distance_m);
#endif
#if HAZE
  c = apply_haze(c, distance_m);
#endif
  o_color = vec4(tone_to_srgb(c), 1.0);
}

#else  // curved meshes

in vec3 v_rel;
in vec3 v_sun_color;
in vec3 v_ambient_color;
#if SHADOW_TAPS > 0
in vec3 v_shadow_coord;
#endif

void main() {
#if SHADOW_TAPS > 0
  // Faces seen from behind (open meshes from model files) get the ambient light only.
  float sun = gl_FrontFacing ? sun_visibility(v_shadow_coord) : 0.0;
  vec3 c = v_sun_color * sun + v_ambient_color;
#else
  vec3 c = (gl_FrontFacing ? v_sun_color : vec3(0.0)) + v_ambient_color;
#endif
#if HAZE
  c = apply_haze(c, length(v_rel));
#endif
  o_color = vec4(tone_to_srgb(c), 1.0);
}
#endif
