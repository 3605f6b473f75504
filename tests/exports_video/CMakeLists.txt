occ_add_test(exports_video_tests
  SOURCES video_writer_test.cpp canvas_test.cpp gif_palette_test.cpp compositor_test.cpp
  LIBS occ_exports
  TIMEOUT 120)

# The `occ video` pipeline (views/video.h) on a small generated scene.
occ_add_test(video_command_tests
  SOURCES video_command_test.cpp
  LIBS occ_views occ_render occ_exports occ_analysis occ_scenes
  TIMEOUT 180)
