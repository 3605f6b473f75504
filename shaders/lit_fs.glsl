// Sun + sky shading with shadow-mapped sun visibility, voxel edge lines and distance haze, the
// way the Embree backend shades a primary hit (render/embree/embree_renderer.cpp).
const int kNumMaterials = 64;
const uint kStripes = 1u << 16;
const uint kEdges = 1u << 17;

uniform vec3 u_albedo2[kNumMaterials];  // second stripe colour of patterned materials
uniform vec3 u_eye;
uniform int u_orthographic;
uniform int u_haze;             // sky background and perspective camera
uniform int u_voxel_edges;
uniform float u_pixel_angle;    // radians per pixel (perspective), metres per pixel (ortho)
uniform float u_voxel_size;

in vec3 v_world;
in vec3 v_normal;
in vec3 v_albedo;
in vec3 v_sun_light;
in vec3 v_ambient_light;
flat in uint v_label;
in vec3 v_shadow_coord;
in vec3 v_grid;
flat in vec3 v_off_plane;

layout(location = 0) out vec4 o_color;

// Faint lines on voxel boundaries so greedy-merged faces still read as cubes; they fade out
// where a voxel covers only a few pixels so distant faces do not alias into moire.
float edge_factor(float distance_m) {
  float footprint = (u_orthographic == 1 ? u_pixel_angle : distance_m * u_pixel_angle) /
                    u_voxel_size;  // voxels per pixel
  float fade = clamp(1.6 - footprint * 4.0, 0.0, 1.0);
  vec3 f = fract(v_grid);
  // Distance to the nearest voxel boundary along the two axes in the face's plane.
  vec3 d = max(min(f, 1.0 - f), v_off_plane);
  float dist = min(d.x, min(d.y, d.z));
  float w = max(0.035, 0.9 * footprint);
  return dist < w ? 1.0 - 0.22 * fade : 1.0;
}

void main() {
  vec3 albedo = v_albedo;
  if ((v_label & kStripes) != 0u) {
    float u = (v_world.x + v_world.y + v_world.z) / 0.35;
    if (u - floor(u) < 0.5) albedo = u_albedo2[int(v_label & 0xFFu)];
  }
  // Faces seen from behind (open meshes from model files) get the ambient light only.
  float sun = gl_FrontFacing ? sun_visibility(v_shadow_coord) : 0.0;
  vec3 c = albedo * (v_sun_light * sun + v_ambient_light);
  float distance_m = length(v_world - u_eye);
  if (u_voxel_edges == 1 && (v_label & kEdges) != 0u) c *= edge_factor(distance_m);
  if (u_haze == 1) c = apply_haze(c, distance_m);
  o_color = vec4(tone_to_srgb(c), 1.0);
}
