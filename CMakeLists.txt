cmake_minimum_required(VERSION 3.25)
project(quadnav VERSION 0.1.0 LANGUAGES CXX)

# quadnav: indoor navigation and control of a small quadrotor (Wierema 2008).
# One CMake target per module; a module links only the modules of its row in
# docs/architecture.md. Warnings are errors, set per target (cmake/QuadnavModule.cmake).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QUADNAV_BUILD_TESTS "Build the GoogleTest suites" ON)
option(QUADNAV_BUILD_BENCH "Build the Google Benchmark programs" ON)
# The test folders to build (default: all). The sanitizer tree of scripts/test builds only those
# whose code handles bytes, text, integers, buffers and threads, and the program's end-to-end tests
# (scripts/build --sanitize sets the list; docs/reliability.md, "Sanitizers"): the floating-point
# flights, Monte Carlo runs and numerics run once, in the Release tree (issue 13 item 8: CI time).
# The modules of src/quadnav/, in dependency order: built below, linked into quadnav_all, and each
# with its test folder (plus the program's, apps, and the cross-module integration).
set(QUADNAV_MODULES io math records ulog onboard telemetry vehicle control sensors estimation replay calibration sim hil sweep)
set(QUADNAV_ALL_TEST_MODULES ${QUADNAV_MODULES} apps integration)
# "all" (the default) is resolved here, not stored as the list, so that a tree configured before a
# test folder was added builds it too (a cached list would keep the old folders).
set(QUADNAV_TEST_MODULES "all" CACHE STRING "Test folders of tests/ to build (all: every one, also those added later)")
if(QUADNAV_TEST_MODULES STREQUAL "all" OR QUADNAV_TEST_MODULES STREQUAL "${QUADNAV_ALL_TEST_MODULES}")
  set(quadnav_test_modules ${QUADNAV_ALL_TEST_MODULES})
else()
  set(quadnav_test_modules ${QUADNAV_TEST_MODULES})
endif()
# Folders whose tests run in the sanitizer tree: a Release tree given them builds there only the
# executables marked RELEASE_ONLY (quadnav_add_test). scripts/test's Release tree names the folders
# that need nothing else of the Release build (docs/reliability.md, "Sanitizers"); a folder added
# later is built whole unless named here.
set(QUADNAV_SANITIZER_RUN_TEST_MODULES "" CACHE STRING
    "Test folders of tests/ whose tests run in the sanitizer tree: only their RELEASE_ONLY tests are built here")
foreach(module IN LISTS quadnav_test_modules QUADNAV_SANITIZER_RUN_TEST_MODULES)
  if(NOT module IN_LIST QUADNAV_ALL_TEST_MODULES)
    message(FATAL_ERROR "QUADNAV_TEST_MODULES/QUADNAV_SANITIZER_RUN_TEST_MODULES: '${module}' is not a test folder (${QUADNAV_ALL_TEST_MODULES})")
  endif()
endforeach()
option(QUADNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QUADNAV_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; scripts/fuzz)" OFF)
# The modules the five fuzzers parse with (fuzz/CMakeLists.txt): their code carries libFuzzer's
# coverage callbacks (cmake/QuadnavModule.cmake).
set(QUADNAV_FUZZ_COVERAGE_MODULES io records ulog telemetry calibration sim CACHE STRING
    "Modules built with -fsanitize=fuzzer-no-link when QUADNAV_FUZZ=ON")
# The sanitizer tree's optimisation, after the build type's (-O3 in Release): -O1 is the usual level
# for ASan (docs/reliability.md, "Sanitizers": compiles in half the time, tests and fuzzers run
# about as fast). Empty: the build type's.
set(QUADNAV_SANITIZE_OPTIMIZATION "-O1" CACHE STRING "Optimisation flag of the QUADNAV_SANITIZE=ON targets")
# The modules of fixed-size floating-point arithmetic (Eigen): in the sanitizer tree they are built
# without UBSan's pointer checks (cmake/QuadnavModule.cmake; docs/reliability.md, "Sanitizers").
set(QUADNAV_SANITIZE_NUMERIC_MODULES math vehicle control estimation CACHE STRING
    "Modules built without -fsanitize=null,alignment,pointer-overflow when QUADNAV_SANITIZE=ON")
option(QUADNAV_PYTHON "Build the Python module (python/; when pybind11-dev is installed)" ON)
option(QUADNAV_PCH "Precompiled headers (standard library, Eigen, GoogleTest) for modules and tests" ON)

include(cmake/QuadnavModule.cmake)
if(QUADNAV_PCH AND CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
  # ccache caches a compile that uses a PCH only with this sloppiness (ccache manual, "Precompiled
  # headers"); the launcher sets it for quadnav's compiles, whatever the user's ccache.conf says.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${CMAKE_CXX_COMPILER_LAUNCHER})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
quadnav_add_pch(quadnav_pch_module HEADERS ${QUADNAV_PCH_MODULE_HEADERS} DEPS Eigen3::Eigen)
if(QUADNAV_FUZZ)
  # The same headers for the modules of QUADNAV_FUZZ_COVERAGE_MODULES, with their coverage flag.
  quadnav_add_pch(quadnav_pch_module_coverage HEADERS ${QUADNAV_PCH_MODULE_HEADERS} DEPS Eigen3::Eigen)
endif()

# Modules, in dependency order.
foreach(module IN LISTS QUADNAV_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/quadnav/${module}/CMakeLists.txt)
    add_subdirectory(src/quadnav/${module})
  endif()
endforeach()
# Everything, for the command-line program and the benchmarks.
add_library(quadnav_all INTERFACE)
foreach(module IN LISTS QUADNAV_MODULES)
  if(TARGET quadnav_${module})
    target_link_libraries(quadnav_all INTERFACE quadnav_${module})
  endif()
endforeach()
quadnav_install_package()
add_subdirectory(apps/quadnav)
quadnav_add_pch(quadnav_pch_app HEADERS ${QUADNAV_PCH_APP_HEADERS} DEPS Eigen3::Eigen CLI11::CLI11 fmt::fmt)
quadnav_use_pch(quadnav quadnav_pch_app)

if(QUADNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  quadnav_add_pch(quadnav_pch_test HEADERS ${QUADNAV_PCH_TEST_HEADERS} DEPS Eigen3::Eigen GTest::gtest)
  add_subdirectory(tests)
endif()
# `import quadnav` (docs/python.md), when pybind11 is installed; not in the sanitizer tree (a Python
# extension would need the sanitizer runtime preloaded into the interpreter).
if(QUADNAV_PYTHON AND NOT QUADNAV_SANITIZE)
  add_subdirectory(python)
endif()

if(QUADNAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "QUADNAV_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(NOT QUADNAV_SANITIZE)
    message(FATAL_ERROR "QUADNAV_FUZZ=ON needs QUADNAV_SANITIZE=ON (the fuzzers run under ASan + UBSan)")
  endif()
  add_subdirectory(fuzz)
endif()

if(QUADNAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
