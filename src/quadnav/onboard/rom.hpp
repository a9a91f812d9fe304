// Constant tables in program memory. On the AVR, a plain `const` array is copied into the
// 8 KiB of RAM at start-up; PROGMEM keeps it in flash and it is read with LPM. On the host the
// same tables are ordinary constant arrays.
#ifndef QUADNAV_ONBOARD_ROM_HPP
#define QUADNAV_ONBOARD_ROM_HPP

#include <stdint.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define QUADNAV_ROM PROGMEM
#else
#define QUADNAV_ROM
#endif

namespace quadnav {
namespace onboard {

inline uint16_t rom_read_u16(const uint16_t* p) {
#if defined(__AVR__)
  return pgm_read_word(p);
#else
  return *p;
#endif
}

inline int16_t rom_read_i16(const int16_t* p) {
#if defined(__AVR__)
  return static_cast<int16_t>(pgm_read_word(p));
#else
  return *p;
#endif
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_ROM_HPP
