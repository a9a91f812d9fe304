# Helpers that give every quadnav target the same flags, per target (never global).

function(quadnav_target_flags target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(QUADNAV_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=all)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      # The sanitizer build uses clang-14 (scripts/test, scripts/fuzz); the gcc Release build is the
      # warnings gate. clang's extra warnings (e.g. -Wunused-private-field) are shown here, not
      # fatal, so that a clang-only warning never stops the runtime checks.
      target_compile_options(${target} PRIVATE -Wno-error)
    endif()
  endif()
  if(QUADNAV_FUZZ)
    # Coverage instrumentation for libFuzzer in every module (the fuzz targets add
    # -fsanitize=fuzzer, which links libFuzzer's main). Tests built in the same tree carry the
    # instrumentation too; without libFuzzer the sanitizer runtime's no-op callbacks take it.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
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
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} PUBLIC ${ARG_DEPS})
    quadnav_target_flags(${target})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    target_compile_features(${target} INTERFACE cxx_std_20)
  endif()
  add_library(quadnav::${name} ALIAS ${target})
endfunction()

# quadnav_add_test(NAME SOURCES ... DEPS ... [LABELS ...])
# One GoogleTest executable; every TEST becomes a ctest case.
function(quadnav_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  quadnav_target_flags(${name})
  target_compile_definitions(${name} PRIVATE
    QUADNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
