file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(quadnav ${app_sources})
target_link_libraries(quadnav PRIVATE quadnav_all CLI11::CLI11 fmt::fmt)
quadnav_target_flags(quadnav)
