// Picks the GlContext implementation at run time (--gl auto|egl|osmesa). Either implementation
// may be missing from a build (OSMesa is gone from Mesa 25; EGL needs libegl-dev): its factory
// then throws, and Auto uses the other.
#include <string>

#include "render/gl/gl_context.h"
#include "scenes/error.h"

namespace occ::gl {

#ifndef OCC_WITH_OSMESA
std::unique_ptr<GlContext> create_osmesa_context() {
  throw Error("OSMesa", "not built into this binary (libosmesa6-dev was missing at build time)");
}
#endif
#ifndef OCC_WITH_EGL
std::unique_ptr<GlContext> create_egl_context() {
  throw Error("EGL", "not built into this binary (libegl-dev was missing at build time)");
}
#endif

namespace {

// A context that is another one, with a description that also says why it was chosen.
class Explained final : public GlContext {
 public:
  Explained(std::unique_ptr<GlContext> inner, std::string why)
      : inner_(std::move(inner)), why_(std::move(why)) {}
  void make_current() override { inner_->make_current(); }
  void* proc_address(const char* name) const override { return inner_->proc_address(name); }
  std::string description() const override { return inner_->description() + " (" + why_ + ")"; }
  GlContextKind kind() const override { return inner_->kind(); }

 private:
  std::unique_ptr<GlContext> inner_;
  std::string why_;
};

}  // namespace

std::unique_ptr<GlContext> create_gl_context(GlContextKind kind) {
  switch (kind) {
    case GlContextKind::Egl:
      return create_egl_context();
    case GlContextKind::OSMesa:
      return create_osmesa_context();
    case GlContextKind::Auto:
      break;
  }
  std::string egl_problem;
  try {
    return create_egl_context();
  } catch (const Error& e) {
    egl_problem = e.what();
  }
  try {
    return std::make_unique<Explained>(create_osmesa_context(),
                                       "--gl auto: EGL failed: " + egl_problem);
  } catch (const Error& e) {
    throw Error("GL", "no context: " + egl_problem + "; " + e.what());
  }
}

}  // namespace occ::gl
