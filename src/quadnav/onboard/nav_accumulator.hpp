// The 381-Hz slot's part of the navigation filter (issue 16 item 2): the gyro and accelerometer
// counts of every slot summed until the navigation step takes them (nav_filter.hpp). Integer
// only, like the rest of the slot: the slot image links no floating point (scripts/avr-bench).
#ifndef QUADNAV_ONBOARD_NAV_ACCUMULATOR_HPP
#define QUADNAV_ONBOARD_NAV_ACCUMULATOR_HPP

#include <stdint.h>

namespace quadnav {
namespace onboard {

// Sums of (count - zero) over `slots` slots, body FRD. Ranges: |count - zero| <= 1023, so an
// int32 sum cannot overflow before 2^31 / 1023 = 2.1e6 slots (91 min); the navigation step
// takes it every few tens of slots and resets it. slots saturates at 65535.
struct NavAccumulator {
  int32_t gyro_counts[3]{0, 0, 0};
  int32_t acc_counts[3]{0, 0, 0};
  uint16_t slots{0};
};

// One slot's signed readings (counts minus the static zero, flight_slot.hpp counts_minus_zero).
inline void nav_accumulate(NavAccumulator& acc, const int16_t gyro[3], const int16_t accel[3]) {
  for (uint8_t i = 0; i < 3; ++i) {
    acc.gyro_counts[i] += gyro[i];
    acc.acc_counts[i] += accel[i];
  }
  if (acc.slots != 0xFFFFu) ++acc.slots;
}

inline void nav_accumulator_reset(NavAccumulator& acc) {
  for (uint8_t i = 0; i < 3; ++i) {
    acc.gyro_counts[i] = 0;
    acc.acc_counts[i] = 0;
  }
  acc.slots = 0;
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_NAV_ACCUMULATOR_HPP
