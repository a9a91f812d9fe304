file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# The 10^6-step soak is its own executable, labelled `soak` (issue 7 item 4).
list(REMOVE_ITEM test_sources ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.cpp)
quadnav_add_test(estimation_test SOURCES ${test_sources} DEPS quadnav::estimation LABELS estimation)
quadnav_add_test(soak_test SOURCES soak_test.cpp DEPS quadnav::estimation LABELS soak COST 20)
