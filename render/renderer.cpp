#include "render/renderer.h"

#include <chrono>

#include "render/backend_factories.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"

namespace occ {

std::string_view backend_name(Backend b) {
  return b == Backend::Embree ? "embree" : "gl";
}

std::optional<Backend> parse_backend(std::string_view name) {
  if (name == "embree") return Backend::Embree;
  if (name == "gl" || name == "osmesa") return Backend::GL;
  return std::nullopt;
}

std::string_view gl_context_name(GlContextKind kind) {
  switch (kind) {
    case GlContextKind::Egl:
      return "egl";
    case GlContextKind::OSMesa:
      return "osmesa";
    case GlContextKind::Auto:
      break;
  }
  return "auto";
}

std::optional<GlContextKind> parse_gl_context(std::string_view name) {
  if (name == "auto") return GlContextKind::Auto;
  if (name == "egl") return GlContextKind::Egl;
  if (name == "osmesa") return GlContextKind::OSMesa;
  return std::nullopt;
}

RenderOutput Renderer::render(const RenderScene& scene, const Camera& camera) {
  const auto start = std::chrono::steady_clock::now();
  camera.validate();
  RenderOutput out = render(*prepare_scene(scene, camera), camera);
  out.milliseconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bool backend_available(Backend backend) {
  switch (backend) {
    case Backend::Embree:
#ifdef OCC_WITH_EMBREE
      return true;
#else
      return false;
#endif
    case Backend::GL:
#ifdef OCC_WITH_GL
      return true;
#else
      return false;
#endif
  }
  return false;
}

std::unique_ptr<Renderer> create_renderer(Backend backend, const RendererOptions& options) {
  switch (backend) {
    case Backend::Embree:
#ifdef OCC_WITH_EMBREE
      return create_embree_renderer();
#else
      break;
#endif
    case Backend::GL:
#ifdef OCC_WITH_GL
      return create_gl_renderer(options.gl_context);
#else
      break;
#endif
  }
  throw Error("renderer", "the " + std::string(backend_name(backend)) +
                              " backend is not built into this binary");
}

}  // namespace occ
