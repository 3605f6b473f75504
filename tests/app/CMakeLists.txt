# The occ executable itself: start-up without libtorch, and the model commands through their plugin.
occ_add_test(app_cli_tests SOURCES app_cli_test.cpp LIBS occ_scenes TIMEOUT 400)
if(TARGET occ)
  add_dependencies(app_cli_tests occ)
endif()
# The world model's flow end to end (generate .. train stages 2 and 3 .. forecast, eval, answer, ask).
occ_add_test(app_world_model_flow_test SOURCES world_model_flow_test.cpp LIBS occ_scenes TIMEOUT 300)
if(TARGET occ)
  add_dependencies(app_world_model_flow_test occ)
endif()
