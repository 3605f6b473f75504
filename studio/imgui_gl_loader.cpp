// Fills the ImGui backend's GL table from a GlContext (see internal/imgui_gl_loader.h).
#include "studio/internal/imgui_gl_loader.h"

#include <string>

#include "render/gl/gl_context.h"
#include "scenes/error.h"

namespace occ::studio {

ImGuiGlTable imgui_gl;

void load_imgui_gl(const occ::gl::GlContext& context) {
  ImGuiGlTable table;
#define OCC_IMGUI_GL_LOAD(type, name)                                         \
  table.name = reinterpret_cast<type>(context.proc_address("gl" #name));      \
  if (table.name == nullptr)                                                  \
    throw Error("studio GL", std::string("the GL context lacks gl") + #name + \
                                 " (ImGui's OpenGL3 backend needs GL 3.3 core or later)");
  OCC_IMGUI_GL_FUNCTIONS(OCC_IMGUI_GL_LOAD)
#undef OCC_IMGUI_GL_LOAD
  imgui_gl = table;
}

}  // namespace occ::studio
