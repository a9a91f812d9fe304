# telemetry: the downlink byte protocol (8-1, table 8-2), frame assembly, raw logs.
# Standard library only; downlink_encoder.hpp is also freestanding C++14 for onboard/ (avr-g++).
file(GLOB telemetry_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(telemetry SOURCES ${telemetry_sources})
