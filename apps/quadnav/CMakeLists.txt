file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(quadnav ${app_sources})
target_link_libraries(quadnav PRIVATE quadnav_all CLI11::CLI11 fmt::fmt)
quadnav_target_flags(quadnav)
# `quadnav report` runs tools/report.py from the source tree (QUADNAV_TOOLS_DIR overrides at run time).
target_compile_definitions(quadnav PRIVATE QUADNAV_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
# The program's sources compile as two unity translation units (CMake UNITY_BUILD): each file
# instantiated CLI11's and fmt's templates again, 11-17 s apiece, ~130 s of CPU per build tree;
# together they take ~35 s (docs/architecture.md, "Build"). Two batches keep both cores busy.
set_target_properties(quadnav PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
