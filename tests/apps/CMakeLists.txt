# End-to-end tests of the command-line program: they run the built `quadnav` binary.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(apps_test SOURCES ${test_sources} DEPS quadnav::io quadnav::math quadnav::records LABELS apps COST 5)
target_compile_definitions(apps_test PRIVATE QUADNAV_EXE="$<TARGET_FILE:quadnav>")
add_dependencies(apps_test quadnav)
