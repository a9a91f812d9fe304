# onboard: freestanding fixed-point code for the ATmega2560 (thesis ch. 8). The same sources
# build here for the host tests and in scripts/avr-bench with avr-g++ (GCC 5.4), so they are
# C++14 with <stdint.h> only, no exceptions, no RTTI, no heap, no floating point.
file(GLOB onboard_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
quadnav_add_module(onboard SOURCES ${onboard_sources})
# quadnav_target_flags() requests cxx_std_20 as a compile feature, which would win over
# CXX_STANDARD; drop it for this target only and pin C++14.
set_target_properties(quadnav_onboard PROPERTIES
  COMPILE_FEATURES ""
  INTERFACE_COMPILE_FEATURES ""
  CXX_STANDARD 14
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF)
target_compile_options(quadnav_onboard PRIVATE -fno-exceptions -fno-rtti)
