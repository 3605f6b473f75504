// The one-line description both context implementations give (GL_RENDERER and GL_VERSION of the
// current context). Private to render/gl.
#pragma once

#include <string>

#include "render/gl/gl_context.h"
#include "scenes/error.h"

namespace occ::gl {

// "<prefix>: <renderer>, <version>" of `context`, which must be current. Throws occ::Error
// (from `where`) when the context has no glGetString.
inline std::string describe_current_context(const GlContext& context, const std::string& prefix,
                                            const char* where) {
  using GetString = const unsigned char* (*)(unsigned);
  auto get_string = reinterpret_cast<GetString>(context.proc_address("glGetString"));
  if (get_string == nullptr) throw Error(where, "glGetString is missing");
  const auto* renderer = get_string(0x1F01 /*GL_RENDERER*/);
  const auto* version = get_string(0x1F02 /*GL_VERSION*/);
  return prefix + ": " + (renderer ? reinterpret_cast<const char*>(renderer) : "?") + ", " +
         (version ? reinterpret_cast<const char*>(version) : "?");
}

}  // namespace occ::gl
