file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(replay_test SOURCES ${test_sources} DEPS quadnav::replay quadnav::sim LABELS replay)

# Real-data sets (broad/ ...) live beside the project, not in it.
set(quadnav_default_data_dir "${PROJECT_SOURCE_DIR}/../shared/data")
if(NOT EXISTS "${quadnav_default_data_dir}")
  set(quadnav_default_data_dir "/work/shared/data")
endif()
set(QUADNAV_DATA_DIR "${quadnav_default_data_dir}" CACHE PATH "Folder of the real-data sets (broad/)")
target_compile_definitions(replay_test PRIVATE QUADNAV_DATA_DIR="${QUADNAV_DATA_DIR}")
