file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(sweep_test SOURCES ${test_sources} DEPS quadnav::sweep LABELS sweep)
# The CLI tests (merge exit codes, `quadnav observe --all`) run the built program.
target_compile_definitions(sweep_test PRIVATE QUADNAV_EXE="$<TARGET_FILE:quadnav>")
add_dependencies(sweep_test quadnav)
