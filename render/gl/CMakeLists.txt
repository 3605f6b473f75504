# The GL 4.5 core backend. Adds its sources to occ_render; GL, EGL and OSMesa types stay inside
# this folder. Its context comes from EGL (libegl-dev + libgl-dev: libEGL and libOpenGL of
# libglvnd) or OSMesa (libosmesa6-dev, gone from Mesa 25), chosen at run time (gl_context.h);
# either may be missing, not both. Shaders live in shaders/: copied next to the binaries (bin/shaders/)
# so they can be edited without a rebuild, and compiled in as the fallback.
pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
pkg_check_modules(EGL QUIET IMPORTED_TARGET egl opengl)
if(NOT OSMESA_FOUND AND NOT EGL_FOUND)
  message(FATAL_ERROR "the GL backend needs EGL (libegl-dev libgl-dev) or OSMesa (libosmesa6-dev)")
endif()

set(occ_gl_shader_dir ${PROJECT_SOURCE_DIR}/shaders)
file(GLOB occ_gl_shaders CONFIGURE_DEPENDS ${occ_gl_shader_dir}/*.glsl)

# Compiled-in copies: one header of raw string literals, regenerated when a shader changes.
set(occ_gl_embedded ${CMAKE_CURRENT_BINARY_DIR}/generated/render/gl/embedded_shaders.h)
add_custom_command(
  OUTPUT ${occ_gl_embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${occ_gl_embedded} -DSHADER_DIR=${occ_gl_shader_dir}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${occ_gl_shaders} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM)

# Run-time copies next to the executables (bin/shaders/*.glsl).
set(occ_gl_shader_copies "")
foreach(shader ${occ_gl_shaders})
  get_filename_component(name ${shader} NAME)
  set(copy ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/shaders/${name})
  add_custom_command(OUTPUT ${copy}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${shader} ${copy}
    DEPENDS ${shader} VERBATIM)
  list(APPEND occ_gl_shader_copies ${copy})
endforeach()
add_custom_target(occ_gl_shaders DEPENDS ${occ_gl_embedded} ${occ_gl_shader_copies})

target_sources(occ_render PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_context.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_functions.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/shader_library.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clip_culling.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_targets.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sun_camera.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_renderer.cpp
  ${occ_gl_embedded})
target_include_directories(occ_render PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
if(OSMESA_FOUND)
  target_sources(occ_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/osmesa_context.cpp)
  target_link_libraries(occ_render PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(occ_render PRIVATE OCC_WITH_OSMESA=1)
endif()
if(EGL_FOUND)
  target_sources(occ_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/egl_context.cpp)
  target_link_libraries(occ_render PRIVATE PkgConfig::EGL)
  target_compile_definitions(occ_render PRIVATE OCC_WITH_EGL=1)
endif()
add_dependencies(occ_render occ_gl_shaders)
