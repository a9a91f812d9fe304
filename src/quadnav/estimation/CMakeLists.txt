file(GLOB estimation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/measurements/*.cpp)
quadnav_add_module(estimation SOURCES ${estimation_sources} DEPS quadnav::math quadnav::records quadnav::io Eigen3::Eigen)
