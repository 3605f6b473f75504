# Figures, plots and meshes (exports/). External tools (node + gltf-validator, pdfinfo, pdftoppm)
# are optional: the tests that need them skip when they are absent.
find_package(assimp REQUIRED)
find_package(EXPAT REQUIRED)

occ_add_test(exports_fig_tests
  SOURCES plots_test.cpp mesh_export_test.cpp figure_test.cpp
  LIBS occ_exports occ_scenes assimp::assimp EXPAT::EXPAT
  TIMEOUT 120)
