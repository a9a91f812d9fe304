# One folder of tests per module; each folder's CMakeLists.txt calls quadnav_add_test.
foreach(module io math records onboard telemetry vehicle control sensors estimation replay calibration sim hil sweep apps integration)
  if(module STREQUAL "integration" AND NOT QUADNAV_BUILD_INTEGRATION_TESTS)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
