# Analysis benchmarks (not tests): run build-*/bin/bench_analysis; figures go to docs/PERFORMANCE.md.
if(TARGET occ_analysis_test_world)
  add_executable(bench_analysis bench_analysis.cpp)
  target_link_libraries(bench_analysis PRIVATE occ_analysis occ_analysis_test_world benchmark::benchmark occ_warnings)
endif()
