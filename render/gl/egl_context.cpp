// EGL implementation of GlContext: a GL 4.5 core context with no surface and no config
// (EGL_KHR_no_config_context + EGL_KHR_surfaceless_context); all drawing goes to framebuffer
// objects. Displays are tried in order: every hardware EGL device (EGL_EXT_platform_device:
// NVIDIA's driver on GPU servers), then Mesa's surfaceless platform (llvmpipe on a machine
// without a GPU), then Mesa's software device.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <string>
#include <vector>

#include "render/gl/context_description.h"
#include "render/gl/gl_context.h"
#include "render/gl/llvmpipe_threads.h"
#include "scenes/error.h"

namespace occ::gl {
namespace {

constexpr const char* kWhere = "EGL";

// The extension list of `display` (EGL_NO_DISPLAY: the client extensions) has `name`.
bool has_extension(EGLDisplay display, const char* name) {
  const char* list = eglQueryString(display, EGL_EXTENSIONS);
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string egl_error_name(EGLint error) {
  switch (error) {
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error " + std::to_string(error);
  }
}

// One display to try: how to open it and what to call it in descriptions and errors.
struct Candidate {
  EGLenum platform = 0;
  void* native = nullptr;  // the EGLDeviceEXT for the device platform
  std::string name;        // "EGL device 0", "EGL surfaceless"
};

std::vector<Candidate> candidates() {
  std::vector<Candidate> hardware, software;
  if (has_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device")) {
    auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint count = 0;
    if (query_devices != nullptr && query_devices(0, nullptr, &count) && count > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
      if (query_devices(count, devices.data(), &count)) {
        for (EGLint i = 0; i < count; ++i) {
          const char* ext = query_device_string != nullptr
                                ? query_device_string(devices[size_t(i)], EGL_EXTENSIONS)
                                : nullptr;
          // Mesa lists llvmpipe as a device too: tried last, after the surfaceless platform
          // (which reaches the same llvmpipe).
          const bool is_software = ext != nullptr && std::strstr(ext, "EGL_MESA_device_software");
          (is_software ? software : hardware)
              .push_back({EGL_PLATFORM_DEVICE_EXT, devices[size_t(i)],
                          "EGL device " + std::to_string(i) + (is_software ? " (software)" : "")});
        }
      }
    }
  }
  std::vector<Candidate> all = hardware;
  if (has_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless"))
    all.push_back({EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "EGL surfaceless"});
  all.insert(all.end(), software.begin(), software.end());
  return all;
}

class EglContext final : public GlContext {
 public:
  // Throws occ::Error naming the candidate and the failing step.
  explicit EglContext(const Candidate& c) : name_(c.name) {
    display_ = eglGetPlatformDisplay(c.platform, c.native, nullptr);
    if (display_ == EGL_NO_DISPLAY) fail("eglGetPlatformDisplay");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display_, &major, &minor)) fail("eglInitialize");
    for (const char* ext : {"EGL_KHR_no_config_context", "EGL_KHR_surfaceless_context"})
      if (!has_extension(display_, ext))
        throw Error(kWhere, name_ + ": the display lacks " + std::string(ext));
    bind_api();
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              4,
                              EGL_CONTEXT_MINOR_VERSION,
                              5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                              EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (context_ == EGL_NO_CONTEXT) fail("eglCreateContext (GL 4.5 core)");
    make_current();
    description_ = describe_current_context(*this, name_, kWhere);
  }
  // The display stays initialised: EGL displays are per process, and eglTerminate would also end
  // every other context on it (another renderer's, the studio's).
  ~EglContext() override {
    if (context_ == EGL_NO_CONTEXT) return;
    if (eglGetCurrentContext() == context_)
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void make_current() override {
    if (eglGetCurrentContext() == context_) return;
    bind_api();  // per thread: a new thread starts on OpenGL ES
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) fail("eglMakeCurrent");
  }
  void* proc_address(const char* name) const override {
    return reinterpret_cast<void*>(eglGetProcAddress(name));
  }
  std::string description() const override { return description_; }
  GlContextKind kind() const override { return GlContextKind::Egl; }

 private:
  void bind_api() {
    if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API)");
  }
  [[noreturn]] void fail(const char* step) {
    const EGLint error = eglGetError();
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    context_ = EGL_NO_CONTEXT;
    throw Error(kWhere, name_ + ": " + step + " failed (" + egl_error_name(error) + ")");
  }

  std::string name_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  std::string description_;
};

}  // namespace

std::unique_ptr<GlContext> create_egl_context() {
  configure_llvmpipe_threads();
  const std::vector<Candidate> all = candidates();
  if (all.empty())
    throw Error(kWhere,
                "neither EGL_EXT_platform_device nor EGL_MESA_platform_surfaceless is offered "
                "(is libegl1 with Mesa or a GPU driver installed?)");
  std::string answers;
  for (const Candidate& c : all) {
    try {
      return std::make_unique<EglContext>(c);
    } catch (const Error& e) {
      answers += std::string(answers.empty() ? "" : "; ") + e.problem();
    }
  }
  throw Error(kWhere, "no display gives a GL 4.5 core context: " + answers);
}

}  // namespace occ::gl
