file(GLOB replay_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(replay SOURCES ${replay_sources} DEPS quadnav::io quadnav::math quadnav::records quadnav::estimation)
