# GL backend frame times (Google Benchmark; never registered with CTest).
if(TARGET occ_render AND TARGET occ_exports)
  get_filename_component(occ_bench_shared_dir ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
  add_executable(bench_render_gl bench_render_gl.cpp)
  target_link_libraries(bench_render_gl PRIVATE occ_render occ_exports occ_scenes benchmark::benchmark occ_warnings)
  if(TARGET occ_malloc)  # the allocator `occ` runs with
    target_link_libraries(bench_render_gl PRIVATE occ_malloc)
  endif()
  target_compile_definitions(bench_render_gl PRIVATE OCC_SHARED_DIR="${occ_bench_shared_dir}")
endif()
