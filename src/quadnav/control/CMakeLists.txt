file(GLOB control_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(control SOURCES ${control_sources} DEPS quadnav::math Eigen3::Eigen)
