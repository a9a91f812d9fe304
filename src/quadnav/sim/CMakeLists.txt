file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(sim SOURCES ${sim_sources}
  DEPS quadnav::io quadnav::math quadnav::records quadnav::vehicle quadnav::control quadnav::sensors quadnav::onboard quadnav::estimation
  quadnav::telemetry quadnav::calibration)
