#include "render/gl/gl_targets.h"

#include <cstdio>
#include <string>

#include "scenes/error.h"

namespace occ::gl {
namespace {

void check_complete(const GlFunctions& gl, GLuint fbo, const char* name) {
  const GLenum status = gl.CheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Error(
        "GL", std::string(name) + " framebuffer is incomplete (status 0x" + [&] {
          char hex[16];
          std::snprintf(hex, sizeof hex, "%04X", status);
          return std::string(hex);
        }() + ")");
}

Texture texture_2d(const GlFunctions& gl, GLenum format, int width, int height) {
  Texture t = make_texture(gl, GL_TEXTURE_2D);
  gl.TextureStorage2D(t.id(), 1, format, width, height);
  gl.TextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  return t;
}

Texture texture_2d_ms(const GlFunctions& gl, GLenum format, int width, int height, int samples) {
  Texture t = make_texture(gl, GL_TEXTURE_2D_MULTISAMPLE);
  gl.TextureStorage2DMultisample(t.id(), samples, format, width, height, GL_TRUE);
  return t;
}

}  // namespace

FrameTargets::FrameTargets(const GlFunctions& gl, int width, int height, int samples)
    : width_(width), height_(height), samples_(samples) {
  depth_ = texture_2d(gl, GL_DEPTH_COMPONENT24, width, height);
  color_ = texture_2d(gl, GL_RGBA8, width, height);
  color_fbo_ = make_framebuffer(gl);
  gl.NamedFramebufferTexture(color_fbo_.id(), GL_COLOR_ATTACHMENT0, color_.id(), 0);
  gl.NamedFramebufferTexture(color_fbo_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  check_complete(gl, color_fbo_.id(), "colour");

  class_id_ = texture_2d(gl, GL_R8UI, width, height);
  view_depth_ = texture_2d(gl, GL_R32F, width, height);
  id_fbo_ = make_framebuffer(gl);
  gl.NamedFramebufferTexture(id_fbo_.id(), GL_COLOR_ATTACHMENT0, class_id_.id(), 0);
  gl.NamedFramebufferTexture(id_fbo_.id(), GL_COLOR_ATTACHMENT1, view_depth_.id(), 0);
  gl.NamedFramebufferTexture(id_fbo_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  gl.NamedFramebufferDrawBuffers(id_fbo_.id(), 2, buffers);
  check_complete(gl, id_fbo_.id(), "id");

  if (samples > 1) {
    msaa_color_ = texture_2d_ms(gl, GL_RGBA8, width, height, samples);
    msaa_depth_ = texture_2d_ms(gl, GL_DEPTH_COMPONENT24, width, height, samples);
    msaa_fbo_ = make_framebuffer(gl);
    gl.NamedFramebufferTexture(msaa_fbo_.id(), GL_COLOR_ATTACHMENT0, msaa_color_.id(), 0);
    gl.NamedFramebufferTexture(msaa_fbo_.id(), GL_DEPTH_ATTACHMENT, msaa_depth_.id(), 0);
    check_complete(gl, msaa_fbo_.id(), "multisampled colour");
  }
  gl.check("creating frame targets");
}

ShadowMap::ShadowMap(const GlFunctions& gl, int size) : size_(size) {
  depth_ = make_texture(gl, GL_TEXTURE_2D);
  gl.TextureStorage2D(depth_.id(), 1, GL_DEPTH_COMPONENT24, size, size);
  // Hardware depth comparison with bilinear filtering: each tap is a 2x2 PCF.
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  // Outside the map is lit. fit_sun_camera() keeps every caster ~5 % of the scene away from the
  // map's edge, so the edge texels always hold the cleared depth 1 and clamping to them gives
  // exactly what a border colour of 1 would; llvmpipe's clamp-to-edge path is cheaper (a 1080p
  // chase frame 51 -> 48 ms).
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TextureParameteri(depth_.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  fbo_ = make_framebuffer(gl);
  gl.NamedFramebufferTexture(fbo_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  gl.NamedFramebufferDrawBuffer(fbo_.id(), GL_NONE);
  gl.NamedFramebufferReadBuffer(fbo_.id(), GL_NONE);
  check_complete(gl, fbo_.id(), "shadow map");
  gl.check("creating the shadow map");
}

}  // namespace occ::gl
