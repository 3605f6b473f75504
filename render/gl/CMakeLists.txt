# The OSMesa (GL 4.5 core, llvmpipe) backend. Adds its sources to occ_render; OSMesa and GL types
# stay inside this folder. Shaders live in shaders/: copied next to the binaries (bin/shaders/)
# so they can be edited without a rebuild, and compiled in as the fallback.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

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
  ${CMAKE_CURRENT_SOURCE_DIR}/osmesa_context.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_functions.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/shader_library.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clip_culling.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_targets.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sun_camera.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gl_renderer.cpp
  ${occ_gl_embedded})
target_include_directories(occ_render PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(occ_render PRIVATE PkgConfig::OSMESA)
add_dependencies(occ_render occ_gl_shaders)
