// Private: the per-backend factories create_renderer() dispatches to. Each is defined in its
// backend's folder (render/embree/, render/gl/) and compiled in only when that backend is.
#pragma once

#include <memory>

#include "render/renderer.h"

namespace occ {

std::unique_ptr<Renderer> create_embree_renderer();  // render/embree/embree_renderer.cpp
std::unique_ptr<Renderer> create_gl_renderer(GlContextKind context);  // render/gl/ (OCC_WITH_GL)

}  // namespace occ
