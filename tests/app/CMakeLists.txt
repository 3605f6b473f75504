# The occ executable itself: start-up without libtorch, and the model commands through their plugin.
occ_add_test(app_cli_tests SOURCES app_cli_test.cpp LIBS occ_scenes TIMEOUT 400)
if(TARGET occ)
  add_dependencies(app_cli_tests occ)
endif()
