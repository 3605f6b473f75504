# Robustness (docs/ROBUSTNESS.md): hostile sizes refused before large allocations, and the
# writers under SIGKILL and a full disk.
find_package(ZLIB REQUIRED)
occ_add_test(test_limits
  SOURCES test_limits.cpp allocation_probe.cpp
  LIBS occ_scenes occ_analysis occ_model_io ZLIB::ZLIB TIMEOUT 120)
# Drives the occ executable (and its model plugin) as a user would.
# fault_probe_writer stands in for a writer that writes in place, to show that the checks fail.
if(TARGET occ AND TARGET occ_model)
  add_executable(fault_probe_writer fault_probe_writer.cpp)
  target_link_libraries(fault_probe_writer PRIVATE occ_scenes occ_warnings)
  occ_add_test(test_fault_injection
    SOURCES test_fault_injection.cpp
    LIBS occ_scenes occ_model_io LABEL slow TIMEOUT 900)
  target_compile_definitions(test_fault_injection PRIVATE
    FAULT_PROBE_WRITER="$<TARGET_FILE:fault_probe_writer>")
  add_dependencies(test_fault_injection occ fault_probe_writer)
endif()
