add_executable(bench_model bench_tokenizer.cpp)
target_link_libraries(bench_model PRIVATE occ_model occ_malloc occ_thread_environment benchmark::benchmark occ_warnings)
get_filename_component(OCC_BENCH_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
target_compile_definitions(bench_model PRIVATE OCC_SHARED_DIR="${OCC_BENCH_SHARED_DIR}")
