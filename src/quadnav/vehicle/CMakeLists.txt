file(GLOB vehicle_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(vehicle SOURCES ${vehicle_sources} DEPS quadnav::math Eigen3::Eigen)
