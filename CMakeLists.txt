cmake_minimum_required(VERSION 3.20)
project(occllama_studio LANGUAGES C CXX)

# Build settings --------------------------------------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Project-wide warnings go through this interface target so third-party code is not affected.
add_library(occ_warnings INTERFACE)
target_compile_options(occ_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

option(OCC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OCC_BUILD_BENCH "Build the Google Benchmark targets" ON)

# Shared third-party packages (Debian) ----------------------------------------------------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(Threads REQUIRED)

# Output layout: binaries in build/bin so shaders and data sit next to them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Libraries, in dependency order: scenes <- {render, analysis, language, exports, model} <- views <- studio <- app.
foreach(dir scenes analysis language render exports model views studio app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(OCC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OCC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
