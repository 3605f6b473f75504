# Renderer tests: projection, BEV exactness, golden images, real sample, edge cases.
occ_add_test(render_tests
  SOURCES render_views_test.cpp
  LIBS occ_render occ_exports occ_scenes
  TIMEOUT 120)
