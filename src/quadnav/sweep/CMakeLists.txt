find_package(Threads REQUIRED)
file(GLOB sweep_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(sweep SOURCES ${sweep_sources}
  DEPS quadnav::sim quadnav::replay quadnav::estimation quadnav::io Threads::Threads)
