# The renderer: one scene description (render_scene.h), cameras, and two backends behind
# renderer.h: Embree ray tracing (render/embree/) and GL rasterising on EGL or OSMesa (render/gl/, whose
# CMakeLists adds its sources to this target). Embree and GL types stay inside their folders.
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)

add_library(occ_render STATIC
  bev.cpp
  camera.cpp
  render_scene.cpp
  renderer.cpp
  scene_geometry.cpp
  shading.cpp
)
target_include_directories(occ_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_render
  PUBLIC occ_scenes
  PRIVATE embree assimp::assimp Threads::Threads occ_warnings)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/embree/embree_renderer.cpp)
  target_sources(occ_render PRIVATE embree/embree_renderer.cpp embree/embree_scene.cpp)
  target_compile_definitions(occ_render PRIVATE OCC_WITH_EMBREE=1)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gl/CMakeLists.txt)
  add_subdirectory(gl)
  target_compile_definitions(occ_render PRIVATE OCC_WITH_GL=1)
endif()
