file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(sim_test SOURCES ${test_sources} DEPS quadnav::sim quadnav::replay LABELS sim)
