# Scenes benchmarks (Google Benchmark; never part of the test suite).
get_filename_component(OCC_BENCH_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
add_executable(bench_scenes_io bench_io.cpp)
target_link_libraries(bench_scenes_io PRIVATE occ_scenes benchmark::benchmark occ_warnings)
target_compile_definitions(bench_scenes_io PRIVATE OCC_SHARED_DIR="${OCC_BENCH_SHARED_DIR}")
# The allocator `occ` runs with (jemalloc, retain, no decay), so datasets open as in `occ info`.
if(TARGET occ_malloc)
  target_link_libraries(bench_scenes_io PRIVATE occ_malloc)
endif()
