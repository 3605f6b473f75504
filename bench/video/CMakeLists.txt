# The `occ video` pipeline end to end (render, compose, encode) on a generated 40-frame scene.
# It compiles app/cmd_video.cpp itself so it times exactly what the command runs.
add_executable(bench_video video_bench.cpp ${PROJECT_SOURCE_DIR}/app/cmd_video.cpp)
target_link_libraries(bench_video PRIVATE
  occ_render occ_exports occ_analysis occ_scenes CLI11::CLI11 benchmark::benchmark occ_warnings)
target_compile_definitions(bench_video PRIVATE OCC_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(TARGET occ_malloc)  # the allocator `occ` runs with
  target_link_libraries(bench_video PRIVATE occ_malloc)
endif()
