# The studio: the whole UI (Dear ImGui windows and the renderer's 3D viewports) drawn offscreen on
# the server and streamed to a browser over a WebSocket (docs/STUDIO.md). UI state and logic are
# apart from the display backend, so tests drive them with synthetic input and no display.
# Boost.Beast, turbojpeg, ImGui and GL types stay inside this folder.
# The page -> studio protocol parser on its own (nlohmann only), so the fuzz build, which has no
# GL, ImGui or Beast, can build its libFuzzer target (tests/fuzz/fuzz_studio_messages.cpp).
add_library(occ_studio_protocol STATIC messages.cpp)
target_include_directories(occ_studio_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_studio_protocol PUBLIC occ_scenes PRIVATE nlohmann_json::nlohmann_json occ_warnings)
if(OCC_FUZZ)
  return()
endif()

pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# `occ studio --window`: the same UI in a native window. GLFW (Debian's libglfw3-dev) opens it;
# the input side is ImGui's GLFW backend, which Debian's libimgui.a ships compiled.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
find_package(Boost 1.74 REQUIRED)

# The page (one static HTML/JS file) compiled in as a raw string literal.
set(occ_studio_page ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html)
set(occ_studio_page_header ${CMAKE_CURRENT_BINARY_DIR}/generated/studio/embedded_page.h)
add_custom_command(
  OUTPUT ${occ_studio_page_header}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${occ_studio_page} -DOUTPUT=${occ_studio_page_header}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${occ_studio_page} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "Embedding the studio page"
  VERBATIM)

# Debian ships ImGui's OpenGL3 backend prebuilt with a gl3w loader that needs libGL/GLX and fails
# under OSMesa ("Failed to initialize OpenGL loader!"), so its source (shipped under the doc
# examples) is compiled here against a loader that takes entry points from our GlContext.
set(occ_imgui_gl3_source /usr/share/doc/libimgui-dev/examples/backends/imgui_impl_opengl3.cpp)
if(NOT EXISTS ${occ_imgui_gl3_source})
  message(FATAL_ERROR "studio: ${occ_imgui_gl3_source} is missing (libimgui-dev 1.86)")
endif()
set_source_files_properties(${occ_imgui_gl3_source} PROPERTIES
  COMPILE_DEFINITIONS IMGUI_IMPL_OPENGL_LOADER_CUSTOM
  COMPILE_OPTIONS "-include;${CMAKE_CURRENT_SOURCE_DIR}/internal/imgui_gl_loader.h;-w")

add_library(occ_studio STATIC
  access.cpp
  camera_control.cpp
  ask.cpp
  exports.cpp
  frame_encoder.cpp
  imgui_gl_loader.cpp
  input.cpp
  panel_scene.cpp
  scene_scores.cpp
  server.cpp
  session.cpp
  studio.cpp
  studio_data.cpp
  token.cpp
  ui.cpp
  ui_renderer.cpp
  view_state.cpp
  window.cpp
  ${occ_imgui_gl3_source}
  ${occ_studio_page_header})
target_include_directories(occ_studio PUBLIC ${PROJECT_SOURCE_DIR}
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated /usr/include/imgui/backends)
target_link_libraries(occ_studio
  PUBLIC occ_scenes occ_render occ_analysis occ_exports occ_views occ_studio_protocol
  PRIVATE PkgConfig::IMGUI PkgConfig::TURBOJPEG PkgConfig::GLFW Boost::headers Threads::Threads nlohmann_json::nlohmann_json
          occ_warnings)
# Tests include the ImGui-facing headers (ui.h, input.h) to drive the UI with synthetic input.
target_link_libraries(occ_studio INTERFACE PkgConfig::IMGUI)
