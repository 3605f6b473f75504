# The studio: UI logic with synthetic input (no display), access rules, the protocol, the server
# over loopback, the native window under Xvfb, and the whole studio in headless Chromium (end to
# end).
if(TARGET occ_studio)
  add_library(occ_studio_test_world STATIC studio_world.cpp)
  target_link_libraries(occ_studio_test_world PUBLIC occ_analysis occ_scenes PRIVATE occ_warnings)
  target_compile_definitions(occ_studio_test_world PRIVATE OCC_BINARY_DIR="${CMAKE_BINARY_DIR}")

  occ_add_test(test_studio_ui
    SOURCES test_ui.cpp
    LIBS occ_studio occ_studio_test_world TIMEOUT 120)
  occ_add_test(test_studio_access
    SOURCES test_access.cpp test_messages.cpp
    LIBS occ_studio TIMEOUT 60)
  occ_add_test(test_studio_server
    SOURCES test_server.cpp
    LIBS occ_studio TIMEOUT 120)
  find_package(Boost 1.74 REQUIRED)
  if(TARGET occ)
    # The exports against the real commands: runs the occ executable (fails when it is missing).
    occ_add_test(test_studio_exports
      SOURCES test_exports.cpp
      LIBS occ_studio occ_studio_test_world TIMEOUT 300)
    target_compile_definitions(test_studio_exports PRIVATE OCC_EXECUTABLE="$<TARGET_FILE:occ>")
    add_dependencies(test_studio_exports occ)
    # The Ask window's `occ ask` child against a tiny world model trained in the test (~40 s).
    occ_add_test(test_studio_ask
      SOURCES test_ask_world_model.cpp
      LIBS occ_studio TIMEOUT 300)
    target_compile_definitions(test_studio_ask PRIVATE OCC_EXECUTABLE="$<TARGET_FILE:occ>")
    add_dependencies(test_studio_ask occ)
    # --window under Xvfb with the real executable (xvfb-run: Debian's xvfb + xauth, test only);
    # fails, never skips, when xvfb-run is missing.
    occ_add_test(test_studio_window
      SOURCES test_window.cpp
      LIBS occ_studio occ_studio_test_world nlohmann_json::nlohmann_json TIMEOUT 120)
    # The click helper sends X events to the window (libx11-dev, test only).
    pkg_check_modules(X11 REQUIRED IMPORTED_TARGET x11)
    add_executable(occ_test_window_click window_click.cpp)
    target_link_libraries(occ_test_window_click PRIVATE PkgConfig::X11
                          nlohmann_json::nlohmann_json occ_warnings)
    target_compile_definitions(test_studio_window PRIVATE
      OCC_EXECUTABLE="$<TARGET_FILE:occ>"
      OCC_WINDOW_CLICK="$<TARGET_FILE:occ_test_window_click>")
    add_dependencies(test_studio_window occ occ_test_window_click)
  endif()
  target_link_libraries(test_studio_server PRIVATE Boost::headers)
endif()

# End to end in headless Chromium (playwright-core from scripts/install-studio-e2e.sh). Fails,
# never skips, when node, the module or the browser is missing.
if(TARGET occ_studio AND TARGET occ)
  find_program(OCC_NODE node)
  if(NOT OCC_NODE)
    set(OCC_NODE node)  # the test then fails with "not found", as it should
  endif()
  add_test(NAME studio_e2e_chromium
    COMMAND ${OCC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/studio_e2e.mjs --occ $<TARGET_FILE:occ>
            --work ${CMAKE_BINARY_DIR}/test_data/studio_e2e
            --screenshots ${CMAKE_BINARY_DIR}/test_data/studio_e2e/screenshots
            --real ${OCC_SHARED_DIR}/data/occ3d_sample/labels.npz)
  set_tests_properties(studio_e2e_chromium PROPERTIES TIMEOUT 600 LABELS "e2e")
endif()
