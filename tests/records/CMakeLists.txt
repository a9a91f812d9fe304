file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(records_test SOURCES ${test_sources} DEPS quadnav::records LABELS records)
