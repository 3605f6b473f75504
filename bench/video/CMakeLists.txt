# The `occ video` pipeline end to end (render, compose, encode) on a generated 40-frame scene.
# It calls views::make_video, which is what the command runs.
add_executable(bench_video video_bench.cpp)
target_link_libraries(bench_video PRIVATE
  occ_views occ_render occ_exports occ_analysis occ_scenes benchmark::benchmark occ_warnings)
target_compile_definitions(bench_video PRIVATE OCC_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(TARGET occ_malloc)  # the allocator `occ` runs with
  target_link_libraries(bench_video PRIVATE occ_malloc)
endif()
