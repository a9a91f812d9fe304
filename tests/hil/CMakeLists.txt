file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(hil_test SOURCES ${test_sources} DEPS quadnav::hil quadnav::sim quadnav::telemetry quadnav::calibration LABELS hil)
