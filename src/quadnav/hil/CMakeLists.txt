# hil: the flight with the onboard code in the loop (its ADC front end over the sensors models,
# thesis ch. 8) and the downlink byte stream of a simulated flight (8-1, table 8-2; raw.bin).
file(GLOB hil_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(hil SOURCES ${hil_sources}
  DEPS quadnav::sim quadnav::io quadnav::math quadnav::vehicle quadnav::sensors quadnav::onboard
  quadnav::calibration quadnav::telemetry)
