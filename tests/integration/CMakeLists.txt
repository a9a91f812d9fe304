file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(integration_test SOURCES ${test_sources}
  DEPS quadnav::sim quadnav::replay quadnav::estimation quadnav_test_numerics LABELS integration COST 60)
