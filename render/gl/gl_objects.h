// RAII owners of GL object names (buffers, vertex arrays, textures, framebuffers, programs).
// Each remembers the function table it was created with; moving transfers ownership.
#pragma once

#include <utility>

#include "render/gl/gl_functions.h"

namespace occ::gl {

enum class ObjectKind { Buffer, VertexArray, Texture, Framebuffer, Program, Shader };

template <ObjectKind kKind>
class GlObject {
 public:
  GlObject() = default;
  GlObject(const GlFunctions& gl, GLuint id) : gl_(&gl), id_(id) {}
  ~GlObject() { reset(); }
  GlObject(GlObject&& o) noexcept : gl_(o.gl_), id_(std::exchange(o.id_, 0)) {}
  GlObject& operator=(GlObject&& o) noexcept {
    if (this != &o) {
      reset();
      gl_ = o.gl_;
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  GlObject(const GlObject&) = delete;
  GlObject& operator=(const GlObject&) = delete;

  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }

  void reset() {
    if (id_ == 0) return;
    if constexpr (kKind == ObjectKind::Buffer) gl_->DeleteBuffers(1, &id_);
    if constexpr (kKind == ObjectKind::VertexArray) gl_->DeleteVertexArrays(1, &id_);
    if constexpr (kKind == ObjectKind::Texture) gl_->DeleteTextures(1, &id_);
    if constexpr (kKind == ObjectKind::Framebuffer) gl_->DeleteFramebuffers(1, &id_);
    if constexpr (kKind == ObjectKind::Program) gl_->DeleteProgram(id_);
    if constexpr (kKind == ObjectKind::Shader) gl_->DeleteShader(id_);
    id_ = 0;
  }

 private:
  const GlFunctions* gl_ = nullptr;
  GLuint id_ = 0;
};

using Buffer = GlObject<ObjectKind::Buffer>;
using VertexArray = GlObject<ObjectKind::VertexArray>;
using Texture = GlObject<ObjectKind::Texture>;
using Framebuffer = GlObject<ObjectKind::Framebuffer>;
using Program = GlObject<ObjectKind::Program>;
using Shader = GlObject<ObjectKind::Shader>;

inline Buffer make_buffer(const GlFunctions& gl) {
  GLuint id = 0;
  gl.CreateBuffers(1, &id);
  return Buffer(gl, id);
}
inline VertexArray make_vertex_array(const GlFunctions& gl) {
  GLuint id = 0;
  gl.CreateVertexArrays(1, &id);
  return VertexArray(gl, id);
}
inline Texture make_texture(const GlFunctions& gl, GLenum target) {
  GLuint id = 0;
  gl.CreateTextures(target, 1, &id);
  return Texture(gl, id);
}
inline Framebuffer make_framebuffer(const GlFunctions& gl) {
  GLuint id = 0;
  gl.CreateFramebuffers(1, &id);
  return Framebuffer(gl, id);
}

}  // namespace occ::gl
