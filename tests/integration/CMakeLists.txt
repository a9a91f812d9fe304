file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(integration_test SOURCES ${test_sources}
  DEPS quadnav::sim quadnav::replay quadnav::estimation LABELS integration asan_slow)
# asan_slow: the 50-run Monte Carlo flights take minutes each under ASan + UBSan + coverage
# (~6 s in Release); scripts/test runs them in the Release build only.
