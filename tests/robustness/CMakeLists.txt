# Robustness (docs/ROBUSTNESS.md): hostile sizes refused before large allocations, and the
# writers under SIGKILL and a full disk.
find_package(ZLIB REQUIRED)
occ_add_test(test_limits
  SOURCES test_limits.cpp allocation_probe.cpp
  LIBS occ_scenes occ_analysis occ_model_io ZLIB::ZLIB TIMEOUT 120)
# Drives the occ executable (and its model plugin) as a user would.
if(TARGET occ AND TARGET occ_model)
  occ_add_test(test_fault_injection
    SOURCES test_fault_injection.cpp
    LIBS occ_scenes occ_model_io LABEL slow TIMEOUT 900)
  add_dependencies(test_fault_injection occ)
endif()
