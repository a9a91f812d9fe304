file(GLOB sensors_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(sensors SOURCES ${sensors_sources} DEPS quadnav::io quadnav::math quadnav::records Eigen3::Eigen)
