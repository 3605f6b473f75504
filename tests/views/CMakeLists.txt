# The view layer (views/): frame references, the step planner, ego-path overlays, panel contents
# and the video pipeline's worker, without rendering (the planner and overlays are pure).
if(TARGET occ_views)
  occ_add_test(views_tests
    SOURCES frame_ref_test.cpp step_planner_test.cpp path_overlay_test.cpp panel_test.cpp
            serial_worker_test.cpp
    LIBS occ_views occ_analysis_test_world TIMEOUT 120)
endif()
