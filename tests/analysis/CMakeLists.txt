# Analysis: metrics (hand-computed and property tests), forecast files, baselines, eval reports.
add_library(occ_analysis_test_world STATIC synthetic_world.cpp)
target_include_directories(occ_analysis_test_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(occ_analysis_test_world PUBLIC occ_scenes PRIVATE occ_warnings)

occ_add_test(test_analysis_occupancy SOURCES test_occupancy_metrics.cpp LIBS occ_analysis TIMEOUT 60)
occ_add_test(test_analysis_planning SOURCES test_planning_metrics.cpp LIBS occ_analysis TIMEOUT 60)
occ_add_test(test_analysis_forecast_io SOURCES test_forecast_io.cpp LIBS occ_analysis occ_analysis_test_world TIMEOUT 60)
occ_add_test(test_analysis_qa SOURCES test_qa_metrics.cpp LIBS occ_analysis occ_analysis_test_world TIMEOUT 60)
occ_add_test(test_analysis_baselines SOURCES test_baselines_eval.cpp LIBS occ_analysis occ_analysis_test_world TIMEOUT 120)
occ_add_test(test_analysis_cli SOURCES test_cli.cpp LIBS occ_analysis_test_world occ_scenes TIMEOUT 120)
occ_add_test(test_analysis_realism SOURCES test_realism.cpp LIBS occ_analysis TIMEOUT 60)
