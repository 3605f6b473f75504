// The procedural sky (render/shading.h sky_radiance) along each pixel's primary ray, or with
// SOLID 1 a solid background colour (a define, not a uniform branch: llvmpipe would compute
// the sky under a mask anyway).
layout(location = 0) out vec4 o_color;

#if SOLID
uniform vec3 u_background_srgb;

void main() { o_color = vec4(u_background_srgb, 1.0); }
#else
in vec3 v_ray;

void main() { o_color = vec4(tone_to_srgb(sky_radiance(normalize(v_ray))), 1.0); }
#endif
