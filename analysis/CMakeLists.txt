# occ_analysis: forecasts on disk, baseline forecasters, and the field's metrics and reports.
add_library(occ_analysis STATIC
  baseline_runner.cpp
  baselines.cpp
  evaluate.cpp
  forecast_runner.cpp
  forecast_io.cpp
  occupancy_metrics.cpp
  parallel.cpp
  planning_metrics.cpp
  protocol.cpp
  realism.cpp
  qa_metrics.cpp
  report.cpp
)
target_include_directories(occ_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_analysis
  PUBLIC occ_scenes
  PRIVATE Threads::Threads occ_warnings)
