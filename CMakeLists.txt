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
option(OCC_WITH_TORCH "Build the libtorch model (off: only its torch-free file formats)" ON)
# docs/ROBUSTNESS.md: AddressSanitizer + UndefinedBehaviorSanitizer over everything built, and
# libFuzzer targets for every parser (clang only; a separate build folder, see scripts/fuzz.sh).
option(OCC_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(OCC_FUZZ "Build only the parsers and their libFuzzer targets (tests/fuzz)" OFF)
if(OCC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "OCC_FUZZ needs clang (libFuzzer): CXX=clang++ CC=clang")
  endif()
  set(OCC_WITH_TORCH OFF)
  set(OCC_BUILD_TESTS OFF)
  set(OCC_BUILD_BENCH OFF)
  # Coverage instrumentation and the sanitizers in the libraries; the targets link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -g)
  add_link_options(-fsanitize=address,undefined)
elseif(OCC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Shared third-party packages (Debian) ----------------------------------------------------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(Threads REQUIRED)

# Output layout: binaries in build/bin so shaders and data sit next to them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Libraries, in dependency order: scenes <- {render, analysis, language, exports, model} <- views <- studio <- app.
set(occ_library_dirs scenes analysis language render exports model views studio app)
if(OCC_FUZZ)
  set(occ_library_dirs scenes analysis model studio)  # the parsers only (studio: its protocol)
endif()
foreach(dir ${occ_library_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(OCC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OCC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(OCC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
