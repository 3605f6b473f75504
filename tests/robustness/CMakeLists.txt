# Robustness (docs/ROBUSTNESS.md): hostile sizes refused before large allocations, and the
# writers under SIGKILL and a full disk.
find_package(ZLIB REQUIRED)
occ_add_test(test_limits
  SOURCES test_limits.cpp allocation_probe.cpp
  LIBS occ_scenes occ_analysis occ_model_io ZLIB::ZLIB TIMEOUT 120)
