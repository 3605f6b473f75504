occ_add_test(exports_video_tests
  SOURCES video_writer_test.cpp canvas_test.cpp gif_palette_test.cpp compositor_test.cpp
  LIBS occ_exports
  TIMEOUT 120)
