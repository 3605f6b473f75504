// The framebuffers of one frame size (colour, id buffers sampled at pixel centres like primary
// rays, optional MSAA colour) and the sun's shadow map.
#pragma once

#include "render/gl/gl_objects.h"

namespace occ::gl {

class FrameTargets {
 public:
  FrameTargets(const GlFunctions& gl, int width, int height, int samples);
  int width() const { return width_; }
  int height() const { return height_; }
  int samples() const { return samples_; }

  // Single-sample: RGBA8 colour (read back) + depth, the depth shared with id_fbo so the id
  // pass doubles as the colour pass's depth pre-pass.
  GLuint color_fbo() const { return color_fbo_.id(); }
  // Single-sample: R8UI class id (attachment 0), R32F view depth (attachment 1), depth.
  GLuint id_fbo() const { return id_fbo_.id(); }
  // samples > 1 only: multisampled RGBA8 + depth, resolved into color_fbo by a blit.
  GLuint msaa_fbo() const { return msaa_fbo_.id(); }

 private:
  int width_, height_, samples_;
  Texture color_, depth_, class_id_, view_depth_, msaa_color_, msaa_depth_;
  Framebuffer color_fbo_, id_fbo_, msaa_fbo_;
};

class ShadowMap {
 public:
  ShadowMap(const GlFunctions& gl, int size);
  int size() const { return size_; }
  GLuint fbo() const { return fbo_.id(); }
  GLuint texture() const { return depth_.id(); }

 private:
  int size_;
  Texture depth_;
  Framebuffer fbo_;
};

}  // namespace occ::gl
