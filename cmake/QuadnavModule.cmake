# Helpers that give every quadnav target the same flags, per target (never global), and install
# every module (quadnav_add_module, quadnav_install_package).

include(GNUInstallDirs)

function(quadnav_target_flags target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
     AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 at -O3 reports bounds errors inside libstdc++'s own inlined std::string code (a string
    # literal pushed into a vector<string>, "..." + std::to_string), depending on what else the
    # translation unit includes (the precompiled headers change it): false positives tracked under
    # GCC's -Warray-bounds meta-bug 56456. Real out-of-bounds accesses are caught at run time by the
    # ASan + UBSan tree (clang-14) that runs every test (scripts/test).
    target_compile_options(${target} PRIVATE -Wno-array-bounds -Wno-stringop-overflow -Wno-stringop-overread -Wno-restrict)
  endif()
  string(REGEX REPLACE "^quadnav_" "" module "${target}")
  if(QUADNAV_SANITIZE)
    # -fno-sanitize=object-size: ASan already stops every access outside an object (its red zones)
    # and -fsanitize=vptr every bad downcast of a polymorphic type, which is what object-size finds;
    # it cost a third of the compile time of the Eigen-heavy files (docs/reliability.md, "Sanitizers").
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize=object-size
      -fno-omit-frame-pointer -fno-sanitize-recover=all ${QUADNAV_SANITIZE_OPTIMIZATION})
    if(module IN_LIST QUADNAV_SANITIZE_NUMERIC_MODULES)
      # Fixed-size Eigen arithmetic: the pointer checks (null, alignment, pointer-overflow) guard
      # byte and buffer handling, which these modules do not do; a null dereference still stops
      # under ASan. Every arithmetic and value check of -fsanitize=undefined stays.
      target_compile_options(${target} PRIVATE -fno-sanitize=null,alignment,pointer-overflow)
    endif()
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      # The sanitizer build uses clang-14 (scripts/test, scripts/fuzz); the gcc Release build is the
      # warnings gate. clang's extra warnings (e.g. -Wunused-private-field) are shown here, not
      # fatal, so that a clang-only warning never stops the runtime checks.
      target_compile_options(${target} PRIVATE -Wno-error)
    endif()
  endif()
  if(QUADNAV_FUZZ AND (module IN_LIST QUADNAV_FUZZ_COVERAGE_MODULES OR target STREQUAL "quadnav_pch_module_coverage"))
    # Coverage instrumentation for libFuzzer in the modules whose code the fuzzers drive (the fuzz
    # targets add -fsanitize=fuzzer, which links libFuzzer's main). Tests built in the same tree
    # carry it too; without libFuzzer the sanitizer runtime's no-op callbacks take it. Not in every
    # module: the callbacks on every comparison made the sanitizer tests' flights 2.3 times slower
    # (docs/reliability.md, "Sanitizers").
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# Precompiled headers (QUADNAV_PCH, default ON). Parsing the standard library, Eigen and GoogleTest
# (CLI11 in the program) took 2-5 s of every translation unit; each PCH below is compiled once per
# build tree and reused (REUSE_FROM) by every module (quadnav_pch_module), test (quadnav_pch_test)
# or source of the program (quadnav_pch_app). They hold
# external headers only: an edit of a quadnav header never rebuilds them, and modules can move
# files freely. A PCH hides a missing #include of one of these headers; -DQUADNAV_PCH=OFF builds
# without them. gcc checks that a PCH is usable (-Winvalid-pch, an error with -Werror).
set(QUADNAV_PCH_STD_HEADERS
  <algorithm> <array> <cmath> <cstddef> <cstdint> <cstdio> <functional> <limits> <memory> <numbers>
  <optional> <sstream> <stdexcept> <string> <string_view> <utility> <vector>)
set(QUADNAV_PCH_MODULE_HEADERS ${QUADNAV_PCH_STD_HEADERS} <Eigen/Core> <Eigen/Geometry>)
set(QUADNAV_PCH_APP_HEADERS ${QUADNAV_PCH_MODULE_HEADERS} <filesystem> <fstream> <CLI/CLI.hpp> <fmt/core.h>)
set(QUADNAV_PCH_TEST_HEADERS ${QUADNAV_PCH_MODULE_HEADERS} <filesystem> <fstream> <random> <gtest/gtest.h>)

# The modules' archives (and the PCH they share) are compiled as position-independent code for
# the Python module (python/), a shared object that links them. -fno-semantic-interposition keeps
# the optimisation of the compiler's default (-fPIE): calls within a module stay direct and
# inlinable, as in a program; only the archives' few accesses to global data go through the GOT.
# A program that reuses their PCH (the benchmarks) is compiled so too: gcc refuses a PCH made with
# other -fpic settings.
function(quadnav_module_pic target)
  if(QUADNAV_PYTHON AND NOT QUADNAV_SANITIZE)
    get_target_property(type ${target} TYPE)
    if(type STREQUAL "EXECUTABLE")
      target_compile_options(${target} PRIVATE -fPIC -fno-semantic-interposition)  # (the property: -fPIE)
    else()
      set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
      target_compile_options(${target} PRIVATE -fno-semantic-interposition)
    endif()
  endif()
endfunction()

# quadnav_add_pch(NAME HEADERS ... DEPS ...): a target that only compiles a PCH, with the flags of
# every quadnav target, for others to reuse (quadnav_use_pch).
function(quadnav_add_pch name)
  cmake_parse_arguments(ARG "" "" "HEADERS;DEPS" ${ARGN})
  if(NOT QUADNAV_PCH)
    return()
  endif()
  set(src ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  if(NOT EXISTS ${src})
    file(WRITE ${src} "// Carrier of the precompiled headers ${name} (cmake/QuadnavModule.cmake).\n")
  endif()
  add_library(${name} OBJECT ${src})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  quadnav_target_flags(${name})
  target_precompile_headers(${name} PRIVATE ${ARG_HEADERS})
  if(name MATCHES "^quadnav_pch_module")
    quadnav_module_pic(${name})  # as the modules that reuse it
  endif()
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Lets ccache cache the PCH and what uses it (no time stamp inside).
    target_compile_options(${name} PRIVATE -Xclang -fno-pch-timestamp)
  endif()
endfunction()

# quadnav_use_pch(TARGET PCH_TARGET): TARGET reuses PCH_TARGET's precompiled headers.
function(quadnav_use_pch target pch)
  if(QUADNAV_PCH AND TARGET ${pch})
    target_precompile_headers(${target} REUSE_FROM ${pch})
    if(pch MATCHES "^quadnav_pch_module")
      quadnav_module_pic(${target})
    endif()
  endif()
endfunction()

# quadnav_add_module(NAME SOURCES ... DEPS ...)
# Defines quadnav_<NAME> (alias quadnav::<NAME>). Headers live beside sources under
# src/quadnav/<NAME>/ and are included as "quadnav/<NAME>/x.hpp".
function(quadnav_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target quadnav_${name})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} PUBLIC ${ARG_DEPS})
    quadnav_target_flags(${target})
    quadnav_module_pic(${target})
    # The module PCH (standard library + Eigen) for every module that sees Eigen through its
    # dependencies; io and telemetry (no Eigen) and onboard (C++14, no exceptions) parse their own.
    set(uses_eigen OFF)
    get_property(eigen_modules GLOBAL PROPERTY QUADNAV_EIGEN_MODULES)
    foreach(dep ${ARG_DEPS})
      if(dep STREQUAL "Eigen3::Eigen" OR dep IN_LIST eigen_modules)
        set(uses_eigen ON)
      endif()
    endforeach()
    if(uses_eigen)
      set_property(GLOBAL APPEND PROPERTY QUADNAV_EIGEN_MODULES quadnav::${name} quadnav_${name})
      if(QUADNAV_FUZZ AND name IN_LIST QUADNAV_FUZZ_COVERAGE_MODULES)
        # clang refuses a PCH built without the coverage flag of the file that includes it.
        quadnav_use_pch(${target} quadnav_pch_module_coverage)
      else()
        quadnav_use_pch(${target} quadnav_pch_module)
      endif()
    endif()
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    target_compile_features(${target} INTERFACE cxx_std_20)
  endif()
  add_library(quadnav::${name} ALIAS ${target})
  quadnav_install_module(${name} "${ARG_DEPS}")
endfunction()

# Installed: every module's archive in the export set quadnavTargets, as quadnav::<NAME>, and its
# headers (those of its folder, subfolders included) under include/quadnav/<NAME>/. Its compile
# flags stay PRIVATE (quadnav_target_flags): a consumer gets the include directory, cxx_std_20 and
# the modules and packages it links, not the warnings. Tests, benchmarks and the PCH carriers are
# no modules and are not installed.
function(quadnav_install_module name deps)
  set(target quadnav_${name})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${target} EXPORT quadnavTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/quadnav/${name}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadnav/${name}
          FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
  foreach(dep IN LISTS deps)
    if(NOT dep MATCHES "^quadnav::")
      quadnav_package_of(${dep} package)  # fails at configure time for a target it does not know
      set_property(GLOBAL APPEND PROPERTY QUADNAV_PACKAGES "${package}")
    endif()
  endforeach()
endfunction()

# The find_dependency() arguments of quadnavConfig.cmake for an external target a module links.
# A module that links another package's target adds it here.
function(quadnav_package_of dep out)
  if(dep STREQUAL "Eigen3::Eigen")
    set(package "Eigen3 3.4 NO_MODULE")
  elseif(dep STREQUAL "yaml-cpp")
    set(package "yaml-cpp")
  elseif(dep STREQUAL "fmt::fmt")
    set(package "fmt")
  elseif(dep STREQUAL "Threads::Threads")
    set(package "Threads")
  else()
    message(FATAL_ERROR "quadnav_add_module: ${dep} is not known to the installed package; add the find_dependency() "
                        "that provides it to quadnav_package_of (cmake/QuadnavModule.cmake)")
  endif()
  set(${out} "${package}" PARENT_SCOPE)
endfunction()

# The CMake package of the installed modules: find_package(quadnav CONFIG) then
# target_link_libraries(app PRIVATE quadnav::estimation). quadnavConfig.cmake finds the packages
# the modules link (find_dependency) and includes the exported targets; quadnavConfigVersion.cmake
# accepts a request for the same major.minor version (0.x: a minor version may change the API).
# Call once, after the last module.
function(quadnav_install_package)
  include(CMakePackageConfigHelpers)
  set(dir ${CMAKE_INSTALL_LIBDIR}/cmake/quadnav)
  install(EXPORT quadnavTargets NAMESPACE quadnav:: DESTINATION ${dir} FILE quadnavTargets.cmake)
  get_property(packages GLOBAL PROPERTY QUADNAV_PACKAGES)
  list(REMOVE_DUPLICATES packages)
  set(QUADNAV_FIND_DEPENDENCIES "")
  foreach(package IN LISTS packages)
    string(APPEND QUADNAV_FIND_DEPENDENCIES "find_dependency(${package})\n")
  endforeach()
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/quadnavConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/quadnavConfig.cmake INSTALL_DESTINATION ${dir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/quadnavConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/quadnavConfig.cmake ${PROJECT_BINARY_DIR}/quadnavConfigVersion.cmake
          DESTINATION ${dir})
endfunction()

# quadnav_add_test(NAME SOURCES ... DEPS ... [LABELS ...] [COST SECONDS] [RELEASE_ONLY])
# One GoogleTest executable; every TEST becomes a ctest case. COST (ctest's COST property of each
# of its cases, roughly its seconds in Release): ctest -j starts the costly ones first, so that the
# run does not end with one long test on one core. ctest replaces it by the measured times after
# the first run in a tree (Testing/Temporary/CTestCostData.txt). RELEASE_ONLY: not built in the
# sanitizer tree (floating-point flights, docs/reliability.md, "Sanitizers"); in a folder of
# QUADNAV_SANITIZER_RUN_TEST_MODULES the Release tree builds only these.
function(quadnav_add_test name)
  cmake_parse_arguments(ARG "RELEASE_ONLY" "COST" "SOURCES;DEPS;LABELS" ${ARGN})
  if(ARG_RELEASE_ONLY AND QUADNAV_SANITIZE)
    return()
  endif()
  if(quadnav_release_only_part AND NOT ARG_RELEASE_ONLY)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  # Eigen for every test: the test PCH has it (a test that does not use it is unaffected).
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main Eigen3::Eigen)
  quadnav_target_flags(${name})
  quadnav_use_pch(${name} quadnav_pch_test)
  target_compile_definitions(${name} PRIVATE
    QUADNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(cost)
  if(ARG_COST)
    set(cost COST ${ARG_COST})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}" ${cost})
endfunction()
