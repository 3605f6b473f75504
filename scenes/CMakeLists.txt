pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# Reading occ_infos.json (dataset_json.cpp): On-Demand splitting and per-scene DOMs.
find_package(simdjson REQUIRED)

add_library(occ_scenes STATIC
  atomic_file.cpp
  classes.cpp
  dataset_json.cpp
  grid.cpp
  info_derive.cpp
  info_json_fields.cpp
  npy.cpp
  npz.cpp
  occ3d_io.cpp
  scene.cpp
  vad_infos.cpp
  voxel_mesh.cpp
  # The procedural world generator (generator.h).
  gen/geometry.cpp
  gen/road_network.cpp
  gen/static_world.cpp
  gen/terrain.cpp
  gen/world_map.cpp
  gen/lidar_labels.cpp
  gen/traffic.cpp
  gen/voxelize.cpp
  gen/sensors.cpp
  gen/scene_builder.cpp
  gen/generator.cpp
)
target_include_directories(occ_scenes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_scenes
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::LIBZIP PkgConfig::LIBDEFLATE simdjson::simdjson occ_warnings)
# std::thread in the generator.
target_link_libraries(occ_scenes PUBLIC Threads::Threads)
