# Figures, plots and meshes (exports/). The glTF validation (node + gltf-validator, from
# scripts/install-deps.sh) and the real Occ3D frame fail when missing; pdftoppm's raster check
# skips without poppler-utils.
find_package(assimp REQUIRED)
find_package(EXPAT REQUIRED)

occ_add_test(exports_fig_tests
  SOURCES plots_test.cpp mesh_export_test.cpp figure_test.cpp
  LIBS occ_exports occ_scenes assimp::assimp EXPAT::EXPAT
  TIMEOUT 120)

# The commands end to end (occ figure / export-mesh / plot on a generated dataset); skipped when
# the occ executable is not built.
occ_add_test(exports_fig_cli_tests
  SOURCES cli_test.cpp
  LIBS occ_exports occ_scenes EXPAT::EXPAT
  TIMEOUT 240)
if(TARGET occ)
  add_dependencies(exports_fig_cli_tests occ)
endif()
