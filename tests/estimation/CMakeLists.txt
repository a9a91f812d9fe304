file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# The 10^6-step soak (issue 7 item 4) and the Monte Carlo consistency runs of filters_test.cpp are
# their own executables, labelled `soak` and `montecarlo` (ctest -L/-LE).
list(REMOVE_ITEM test_sources ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/filters_test.cpp)
quadnav_add_test(estimation_test SOURCES ${test_sources} DEPS quadnav::estimation quadnav_test_numerics LABELS estimation)
quadnav_add_test(soak_test SOURCES soak_test.cpp DEPS quadnav::estimation quadnav_test_numerics LABELS soak COST 20)
quadnav_add_test(filters_test SOURCES filters_test.cpp DEPS quadnav::estimation quadnav_test_numerics LABELS montecarlo COST 10)
