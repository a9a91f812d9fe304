# sim: the fixed-rate closed loop flown on the truth or on the in-loop estimate, scenarios,
# disturbances, the flight's logs (truth, commands, sensors, estimate) and in-memory flights.
file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(sim SOURCES ${sim_sources}
  DEPS quadnav::io quadnav::math quadnav::records quadnav::vehicle quadnav::control quadnav::sensors quadnav::estimation)
