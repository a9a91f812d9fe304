# Host tests of the onboard module. The allocation guard replaces the global allocation
# functions, so it is an executable of its own; the navigation filter's flights against the host
# filter need the simulator and the replay (Eigen-heavy), so they are one more.
file(GLOB onboard_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM onboard_test_sources ${CMAKE_CURRENT_SOURCE_DIR}/noheap_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/nav_flight_test.cpp)
quadnav_add_test(onboard_test SOURCES ${onboard_test_sources} DEPS quadnav::onboard quadnav::math LABELS onboard)
quadnav_add_test(onboard_noheap_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/noheap_test.cpp
  DEPS quadnav::onboard LABELS onboard)
# Floating-point flights run in the Release tree only (docs/reliability.md, "Sanitizers").
quadnav_add_test(onboard_nav_flight_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/nav_flight_test.cpp
  DEPS quadnav::onboard quadnav::replay quadnav::sim quadnav::math LABELS onboard COST 10 RELEASE_ONLY)
