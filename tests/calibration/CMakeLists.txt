file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM test_sources ${CMAKE_CURRENT_SOURCE_DIR}/consistency_test.cpp)
quadnav_add_test(calibration_test SOURCES ${test_sources} DEPS quadnav::calibration LABELS calibration)

# The App. C numbers against the other modules that carry them (onboard host scaling, sensor
# bit sizes). Separate so that the calibration suite does not depend on those modules building.
if(TARGET quadnav::onboard AND TARGET quadnav::sensors)
  quadnav_add_test(calibration_consistency_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/consistency_test.cpp
                   DEPS quadnav::calibration quadnav::onboard quadnav::sensors LABELS calibration)
endif()
