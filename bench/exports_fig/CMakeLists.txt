get_filename_component(OCC_SHARED_DIR_BENCH ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
add_executable(bench_exports_fig bench_exports_fig.cpp)
target_link_libraries(bench_exports_fig PRIVATE occ_exports occ_scenes benchmark::benchmark occ_warnings)
target_compile_definitions(bench_exports_fig PRIVATE OCC_SHARED_DIR="${OCC_SHARED_DIR_BENCH}")
