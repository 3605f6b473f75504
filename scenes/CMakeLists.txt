pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

add_library(occ_scenes STATIC
  atomic_file.cpp
  classes.cpp
  dataset_json.cpp
  grid.cpp
  npy.cpp
  npz.cpp
  occ3d_io.cpp
  scene.cpp
  voxel_mesh.cpp
)
target_include_directories(occ_scenes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_scenes
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::LIBZIP occ_warnings)
