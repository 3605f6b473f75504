// A current OpenGL 4.5 core context without a window: EGL (Mesa's surfaceless platform, or a
// GPU through EGL's device platform) or OSMesa (llvmpipe; dropped in Mesa 25). The renderer sees
// only this interface; no GL, EGL or OSMesa type appears here, so the studio can draw its UI with
// a context of its own from the same factory.
#pragma once

#include <memory>
#include <string>

#include "render/renderer.h"  // GlContextKind

namespace occ::gl {

class GlContext {
 public:
  virtual ~GlContext() = default;
  // Binds the context to the calling thread. The renderer draws into its own framebuffer
  // objects, so the context's default framebuffer (if any) is never used.
  virtual void make_current() = 0;
  // Address of a GL entry point, or nullptr when the implementation lacks it.
  virtual void* proc_address(const char* name) const = 0;
  // "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6", for
  // logs and docs.
  virtual std::string description() const = 0;
  // Which implementation this is (never Auto).
  virtual GlContextKind kind() const = 0;
};

// A GL 4.5 core context from OSMesa (llvmpipe). Sets LP_NUM_THREADS to the core count first when
// the user has not set it, because llvmpipe reads it once, when the first context is created.
// Throws occ::Error when OSMesa is not built in or cannot give a 4.5 core context.
std::unique_ptr<GlContext> create_osmesa_context();

// A GL 4.5 core context from EGL without a surface: each hardware device of
// EGL_EXT_platform_device first, then Mesa's surfaceless platform, then Mesa's software device.
// Sets LP_NUM_THREADS like create_osmesa_context() in case it lands on llvmpipe. Throws occ::Error
// naming what each platform answered when none gives a 4.5 core context, or when EGL is not built
// in.
std::unique_ptr<GlContext> create_egl_context();

// Egl or OSMesa as asked; Auto: EGL when it initialises, else OSMesa (the description then says
// why EGL was not used). Throws occ::Error when the asked kind (for Auto: both) fails.
std::unique_ptr<GlContext> create_gl_context(GlContextKind kind);

}  // namespace occ::gl
