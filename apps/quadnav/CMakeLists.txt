file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(quadnav ${app_sources})
target_link_libraries(quadnav PRIVATE quadnav_all CLI11::CLI11 fmt::fmt)
quadnav_target_flags(quadnav)
# `quadnav report` runs tools/report.py from the source tree (QUADNAV_TOOLS_DIR overrides at run time).
target_compile_definitions(quadnav PRIVATE QUADNAV_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
