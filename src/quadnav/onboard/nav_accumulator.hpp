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
// The magnetometer and IR readings of the period are summed too (nav_measurements_from_counts()
// in nav_filter.hpp makes their means): per sensor the number of readings (saturating at 255)
// and the sum of the slot indices at which they came (their mean age); |mag| <= 32768 and IR
// counts <= 1023, so no sum overflows before 255 readings.
struct NavAccumulator {
  int32_t gyro_counts[3]{0, 0, 0};
  int32_t acc_counts[3]{0, 0, 0};
  uint16_t slots{0};
  int32_t mag_counts[3]{0, 0, 0};
  uint8_t mag_n{0};
  uint16_t mag_slot_sum{0};  // sum of `slots` at each reading: <= 255 * 255 if periods stay < 256 slots
  int32_t mag_gyro_sum[3]{0, 0, 0};  // sum of gyro_counts at each reading: |.| <= 255 * 1023 * 255
  int32_t ir_counts[6]{0, 0, 0, 0, 0, 0};
  uint8_t ir_n[6]{0, 0, 0, 0, 0, 0};
  uint16_t ir_slot_sum[6]{0, 0, 0, 0, 0, 0};
};

// One slot's signed readings (counts minus the static zero, flight_slot.hpp counts_minus_zero).
// Written out (no loop): 6 int32 additions, about 130 cycles on the AVR.
inline void nav_accumulate(NavAccumulator& acc, const int16_t gyro[3], const int16_t accel[3]) {
  acc.gyro_counts[0] += gyro[0];
  acc.gyro_counts[1] += gyro[1];
  acc.gyro_counts[2] += gyro[2];
  acc.acc_counts[0] += accel[0];
  acc.acc_counts[1] += accel[1];
  acc.acc_counts[2] += accel[2];
  if (acc.slots != 0xFFFFu) ++acc.slots;
}

// The same from raw 10-bit ADC readings and their zeros, both in 0..1023 (so the difference is
// in -1023..1023 and needs no saturation): the slot's form, gyro x y z then acc x y z.
inline void nav_accumulate_adc(NavAccumulator& acc, const uint16_t raw[6], const uint16_t zero[6]) {
  acc.gyro_counts[0] += static_cast<int16_t>(raw[0] - zero[0]);
  acc.gyro_counts[1] += static_cast<int16_t>(raw[1] - zero[1]);
  acc.gyro_counts[2] += static_cast<int16_t>(raw[2] - zero[2]);
  acc.acc_counts[0] += static_cast<int16_t>(raw[3] - zero[3]);
  acc.acc_counts[1] += static_cast<int16_t>(raw[4] - zero[4]);
  acc.acc_counts[2] += static_cast<int16_t>(raw[5] - zero[5]);
  if (acc.slots != 0xFFFFu) ++acc.slots;
}

// A new magnetometer reading (all three axes, counts) during the current period.
inline void nav_accumulate_mag(NavAccumulator& acc, const int16_t mag[3]) {
  if (acc.mag_n == 0xFFu) return;
  for (uint8_t i = 0; i < 3; ++i) {
    acc.mag_counts[i] += mag[i];
    acc.mag_gyro_sum[i] += acc.gyro_counts[i];  // the rotation since the reading, at the step
  }
  ++acc.mag_n;
  acc.mag_slot_sum = static_cast<uint16_t>(acc.mag_slot_sum + acc.slots);
}

// A new reading of IR sensor s (0..5, ADC counts; 0 = nothing seen, not summed). Push a reading
// only when the sensor has a new one (the Sharp sensors update at 26..70 Hz, the ADC reads them
// at 381 Hz): the filter takes R / n.
inline void nav_accumulate_ir(NavAccumulator& acc, uint8_t s, uint16_t counts) {
  if (counts == 0 || acc.ir_n[s] == 0xFFu) return;
  acc.ir_counts[s] += counts;
  ++acc.ir_n[s];
  acc.ir_slot_sum[s] = static_cast<uint16_t>(acc.ir_slot_sum[s] + acc.slots);
}

inline void nav_accumulator_reset(NavAccumulator& acc) {
  for (uint8_t i = 0; i < 3; ++i) {
    acc.gyro_counts[i] = 0;
    acc.acc_counts[i] = 0;
    acc.mag_counts[i] = 0;
    acc.mag_gyro_sum[i] = 0;
  }
  acc.slots = 0;
  acc.mag_n = 0;
  acc.mag_slot_sum = 0;
  for (uint8_t i = 0; i < 6; ++i) {
    acc.ir_counts[i] = 0;
    acc.ir_n[i] = 0;
    acc.ir_slot_sum[i] = 0;
  }
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_NAV_ACCUMULATOR_HPP
