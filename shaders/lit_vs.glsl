// Lit meshes (voxels, ground, ego vehicle, trajectories). The id pre-pass (id_vs.glsl) must
// produce bit-identical depth, hence `invariant` and the same expression for gl_Position.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_albedo;  // linear RGB
layout(location = 3) in uint a_label;   // bits 0-7 material, 8-15 pixel class, 16 stripes, 17 edges

uniform mat4 u_view_projection;

invariant gl_Position;
out vec3 v_world;
out vec3 v_normal;
out vec3 v_albedo;
out vec3 v_sun_light;      // sun radiance times n.l, before shadowing
out vec3 v_ambient_light;  // hemispherical sky light
flat out uint v_label;
out vec3 v_shadow_coord;  // shadow_coord of the front side (back faces get no sun)
out vec3 v_grid;          // position in voxel units from the grid origin (edge lines)
flat out vec3 v_off_plane;  // 1 on the axis along the face normal, 0 in the face's plane

uniform vec3 u_grid_origin;
uniform float u_voxel_size;

void main() {
  v_world = a_position;
  v_normal = a_normal;
  v_albedo = a_albedo;
  v_label = a_label;
  // shade_surface's terms per vertex: voxel faces are flat, so this is exact for them and
  // saves llvmpipe the work per pixel; tubes and the car get Gouraud shading.
  sun_and_sky_light(normalize(a_normal), v_sun_light, v_ambient_light);
  // Affine per-pixel inputs moved here: exact under interpolation on flat faces.
  v_shadow_coord = shadow_coord(a_position, a_normal);
  v_grid = (a_position - u_grid_origin) / u_voxel_size;
  v_off_plane = step(0.5, abs(a_normal));
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
