# Writers for what people look at and share: PNG images (here), videos, figures and meshes
# (their engineers add their sources to this target).
find_package(PNG REQUIRED)
# ISA-L's igzip deflates PNG image data at the default settings (see png.cpp).
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET libisal)

add_library(occ_exports STATIC
  png.cpp
)

# Canvas (Cairo) and video writers (FFmpeg): third-party types stay in these .cpp files.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale)
target_sources(occ_exports PRIVATE
  canvas.cpp
  ffmpeg_sink.cpp
  gif_palette.cpp
  png_sequence_sink.cpp
  video_compositor.cpp
  video_writer.cpp
)
target_link_libraries(occ_exports PRIVATE PkgConfig::CAIRO PkgConfig::FFMPEG)
target_include_directories(occ_exports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_exports
  PUBLIC occ_scenes
  PRIVATE PNG::PNG PkgConfig::ISAL occ_warnings)

# Meshes (assimp): assimp types stay in mesh_export.cpp and assimp_memory_io.cpp.
find_package(assimp REQUIRED)
target_sources(occ_exports PRIVATE
  assimp_memory_io.cpp
  mesh_export.cpp
  mesh_geometry.cpp
)
target_link_libraries(occ_exports PRIVATE assimp::assimp)

# Paper figures and metric plots (drawn on the Cairo canvas).
target_sources(occ_exports PRIVATE
  figure.cpp
  page.cpp
  plots.cpp
)
