# One folder of GoogleTest suites per library; each registers its own tests with CTest.
# Labels: "slow" for suites over ~20 s, "python" for those that need python3-numpy.
find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find fixtures through these definitions, never through the working directory.
set(OCC_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
get_filename_component(OCC_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)

function(occ_add_test name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main occ_warnings)
  target_compile_definitions(${name} PRIVATE
    OCC_TEST_DATA_DIR="${OCC_TEST_DATA_DIR}"
    OCC_SHARED_DIR="${OCC_SHARED_DIR}"
    OCC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    OCC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(OCC_SANITIZE)
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 3")  # ASan + UBSan code runs 2-3x slower
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${T_LABEL}")
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
