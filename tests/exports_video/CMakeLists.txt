occ_add_test(exports_video_tests
  SOURCES video_writer_test.cpp canvas_test.cpp gif_palette_test.cpp compositor_test.cpp
  LIBS occ_exports
  TIMEOUT 120)

# The `occ video` pipeline (app/cmd_video.cpp) on a small generated scene.
occ_add_test(video_command_tests
  SOURCES video_command_test.cpp ${PROJECT_SOURCE_DIR}/app/cmd_video.cpp
  LIBS occ_render occ_exports occ_analysis occ_scenes CLI11::CLI11
  TIMEOUT 180)
