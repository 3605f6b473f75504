# Renderer benchmarks (Google Benchmark; never run by CTest).
get_filename_component(OCC_BENCH_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE occ_render occ_exports occ_scenes benchmark::benchmark occ_warnings)
# The allocator `occ` runs with (jemalloc, retain, no decay), so frames are timed as users get them.
if(TARGET occ_malloc)
  target_link_libraries(render_bench PRIVATE occ_malloc)
endif()
target_compile_definitions(render_bench PRIVATE OCC_SHARED_DIR="${OCC_BENCH_SHARED_DIR}")
