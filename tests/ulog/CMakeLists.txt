# The ULog reader and the PX4 import (hand-built bytes, the two logs of ../shared/data/px4/), and
# `quadnav import ulog` end to end (it runs the built binary, as tests/apps does).
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(ulog_test SOURCES ${test_sources} DEPS quadnav::ulog LABELS ulog)
if(NOT DEFINED QUADNAV_DATA_DIR)  # tests/replay sets the same cache variable the same way
  set(QUADNAV_DATA_DIR "/work/shared/data")
  if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/data")
    set(QUADNAV_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data")
  endif()
endif()
if(TARGET ulog_test)  # (not in a Release tree that leaves this folder's tests to the sanitizer tree)
  target_compile_definitions(ulog_test PRIVATE QUADNAV_DATA_DIR="${QUADNAV_DATA_DIR}" QUADNAV_EXE="$<TARGET_FILE:quadnav>")
  add_dependencies(ulog_test quadnav)
endif()
