file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(io SOURCES ${io_sources} DEPS yaml-cpp)
