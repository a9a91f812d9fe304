file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(control_test SOURCES ${test_sources} DEPS quadnav::control quadnav_test_numerics LABELS control)
