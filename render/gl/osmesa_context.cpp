// OSMesa implementation of GlContext: a GL 4.5 core context on llvmpipe with a 1x1 default
// framebuffer (all drawing goes to framebuffer objects).
#include <GL/osmesa.h>

#include <string>

#include "render/gl/context_description.h"
#include "render/gl/gl_context.h"
#include "render/gl/llvmpipe_threads.h"
#include "scenes/error.h"

namespace occ::gl {
namespace {

constexpr const char* kWhere = "OSMesa";

class OsmesaContext final : public GlContext {
 public:
  OsmesaContext() {
    configure_llvmpipe_threads();
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           4,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           5,
                           0};
    context_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (context_ == nullptr)
      throw Error(kWhere,
                  "cannot create a GL 4.5 core context (is libosmesa6 with llvmpipe installed?)");
    make_current();
    description_ = describe_current_context(*this, "OSMesa", kWhere);
  }
  ~OsmesaContext() override {
    if (context_ != nullptr) OSMesaDestroyContext(context_);
  }
  OsmesaContext(const OsmesaContext&) = delete;
  OsmesaContext& operator=(const OsmesaContext&) = delete;

  void make_current() override {
    if (!OSMesaMakeCurrent(context_, pixel_, GL_UNSIGNED_BYTE, 1, 1))
      throw Error(kWhere, "OSMesaMakeCurrent failed");
  }
  void* proc_address(const char* name) const override {
    return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
  }
  std::string description() const override { return description_; }
  GlContextKind kind() const override { return GlContextKind::OSMesa; }

 private:
  OSMesaContext context_ = nullptr;
  unsigned char pixel_[4] = {0, 0, 0, 0};  // the unused 1x1 default framebuffer
  std::string description_;
};

}  // namespace

std::unique_ptr<GlContext> create_osmesa_context() {
  return std::make_unique<OsmesaContext>();
}

}  // namespace occ::gl
