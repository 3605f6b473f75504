# Renderer tests: cameras and projection, BEV exactness, voxel meshing, scenes (empty, full,
# diff, mask, models), golden images (OCC_UPDATE_GOLDEN=1 rewrites them), PNG IO.
occ_add_test(render_tests
  SOURCES camera_test.cpp projection_test.cpp voxel_mesh_test.cpp render_scene_test.cpp
          render_views_test.cpp golden_test.cpp png_test.cpp
  LIBS occ_render occ_exports occ_scenes
  TIMEOUT 120)
