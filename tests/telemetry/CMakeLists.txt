file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
quadnav_add_test(telemetry_test SOURCES ${test_sources} DEPS quadnav::telemetry LABELS telemetry)

# downlink_encoder.hpp must stay freestanding C++14 for the onboard/ firmware. Two checks:
# avr-g++ for the ATmega2560 (8-1), and the host compiler without the C++ library headers and
# without floating-point registers (any float/double use is then an error).
set(telemetry_freestanding_src ${CMAKE_CURRENT_SOURCE_DIR}/freestanding_check.cpp)
find_program(QUADNAV_AVR_GXX avr-g++)
if(QUADNAV_AVR_GXX)
  add_test(NAME TelemetryFreestanding.BuildsWithAvrGxx
           COMMAND ${QUADNAV_AVR_GXX} -std=c++14 -mmcu=atmega2560 -Os -ffreestanding -fno-exceptions -fno-rtti
                   -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wold-style-cast -Werror
                   -I${PROJECT_SOURCE_DIR}/src -c ${telemetry_freestanding_src}
                   -o ${CMAKE_CURRENT_BINARY_DIR}/freestanding_check_avr.o)
  set_tests_properties(TelemetryFreestanding.BuildsWithAvrGxx PROPERTIES LABELS telemetry)
else()
  message(STATUS "avr-g++ not found: the AVR build check of downlink_encoder.hpp is skipped")
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME TelemetryFreestanding.BuildsAsC++14WithoutLibraryOrFloat
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++14 -ffreestanding -fno-exceptions -fno-rtti -nostdinc++
                   -mgeneral-regs-only -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wold-style-cast -Werror
                   -I${PROJECT_SOURCE_DIR}/src -c ${telemetry_freestanding_src}
                   -o ${CMAKE_CURRENT_BINARY_DIR}/freestanding_check_host.o)
  set_tests_properties(TelemetryFreestanding.BuildsAsC++14WithoutLibraryOrFloat PROPERTIES LABELS telemetry)
endif()
