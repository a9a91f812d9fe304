file(GLOB math_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(math SOURCES ${math_sources} DEPS Eigen3::Eigen)
