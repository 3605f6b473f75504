// A current OpenGL 4.5 core context without a window. The renderer sees only this interface, so
// an EGL (surfaceless) context can replace OSMesa (dropped in Mesa 25) without touching it.
#pragma once

#include <memory>
#include <string>

namespace occ::gl {

class GlContext {
 public:
  virtual ~GlContext() = default;
  // Binds the context to the calling thread. The renderer draws into its own framebuffer
  // objects, so the context's default framebuffer is never used.
  virtual void make_current() = 0;
  // Address of a GL entry point, or nullptr when the implementation lacks it.
  virtual void* proc_address(const char* name) const = 0;
  // "OSMesa: llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6", for logs and docs.
  virtual std::string description() const = 0;
};

// A GL 4.5 core context from OSMesa (llvmpipe). Sets LP_NUM_THREADS to the core count first when
// the user has not set it, because llvmpipe reads it once, when the first context is created.
// Throws occ::Error when OSMesa cannot give a 4.5 core context.
std::unique_ptr<GlContext> create_osmesa_context();

}  // namespace occ::gl
