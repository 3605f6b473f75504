#include "render/gl/gl_functions.h"

#include <string>

#include "render/gl/gl_context.h"
#include "scenes/error.h"

namespace occ::gl {
namespace {

const char* error_name(GLenum error) {
  switch (error) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

}  // namespace

GlFunctions::GlFunctions(const GlContext& context) {
#define OCC_GL_LOAD(type, name)                                                           \
  name = reinterpret_cast<type>(context.proc_address("gl" #name));                        \
  if (name == nullptr) throw Error("GL", "the context lacks gl" #name " (GL 4.5 core is " \
                                                                      "required)");
  OCC_GL_FUNCTIONS(OCC_GL_LOAD)
#undef OCC_GL_LOAD
}

void GlFunctions::check(const char* step) const {
  GLenum error = GetError();
  if (error == GL_NO_ERROR) return;
  std::string names = error_name(error);
  // Drain the queue so the next check reports only new errors.
  for (int n = 0; n < 8 && (error = GetError()) != GL_NO_ERROR; ++n)
    names += std::string(", ") + error_name(error);
  throw Error("GL", std::string(step) + ": " + names);
}

}  // namespace occ::gl
