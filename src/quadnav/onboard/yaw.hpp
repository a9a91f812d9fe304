// Yaw from the magnetometer, thesis (8-6)..(8-9).
//
// Inputs: magnetometer counts (MicroMag3, 16-bit two's complement, body FRD axes), any int16;
// roll and pitch as binary angles (65536 = one turn). Output: the magnetic heading
// psi = atan2(-Y_H, X_H) as a binary angle in [-32768, 32767], 0 = magnetic north, positive
// clockwise seen from above (NED yaw). Scale-free: only the direction of the field matters.
// Error against the exact formula: <= 0.02 deg from atan2_bam plus the sin/cos table error.
#ifndef QUADNAV_ONBOARD_YAW_HPP
#define QUADNAV_ONBOARD_YAW_HPP

#include <stdint.h>

#include "quadnav/onboard/fixed.hpp"
#include "quadnav/onboard/trig.hpp"

namespace quadnav {
namespace onboard {

enum class YawMode : uint8_t {
  tilt_compensated,  // (8-6)..(8-8)
  small_angle,       // (8-9)
};

// Horizontal field components X_H, Y_H in Q12 counts, (8-7) and (8-8), for any accumulator
// type W (int32_t on the target, a checked int64 shadow in the tests). The products of two
// table values are taken to Q12 with a two-byte shift, so every multiplication is 16x16 -> 32
// and no shift loops are needed on the AVR.
// Overflow: |sin|, |cos| <= 2^14, so |Y_H| <= 2 * 2^15 * 2^14 / 4 = 2^28 and
// |X_H| <= 2^15 * 2^14 / 4 + 2 * 2^15 * 2^12 = 2^28 + 2^28; -Y_H cannot overflow either.
// Precision: the Q12 products lose 2^-12 of relative precision, at most 0.014 deg of heading.
template <typename W>
inline void yaw_horizontal_field(int16_t mx, int16_t my, int16_t mz, int16_t sin_roll,
                                 int16_t cos_roll, int16_t sin_pitch, int16_t cos_pitch,
                                 W& x_h, W& y_h) {
  // (8-7) Y_H = My cos(phi) - Mz sin(phi), Q14 -> Q12.
  y_h = shift_round<2>(W(mul16(my, cos_roll)) - W(mul16(mz, sin_roll)));
  // (8-8) X_H = Mx cos(theta) + My sin(theta) sin(phi) + Mz sin(theta) cos(phi).
  const auto st_sf = static_cast<int16_t>(static_cast<int32_t>(
      shift_round<16>(W(mul16(sin_pitch, sin_roll)))));  // Q12, |.| <= 2^12
  const auto st_cf = static_cast<int16_t>(static_cast<int32_t>(
      shift_round<16>(W(mul16(sin_pitch, cos_roll)))));
  x_h = shift_round<2>(W(mul16(mx, cos_pitch))) + W(mul16(my, st_sf)) +
        W(mul16(mz, st_cf));
}

// (8-6) with (8-7), (8-8): tilt-compensated heading.
int16_t yaw_tilt_compensated_bam(int16_t mx, int16_t my, int16_t mz, int16_t roll_bam,
                                 int16_t pitch_bam);

// (8-9): small-angle heading atan2(-My, Mx).
int16_t yaw_small_angle_bam(int16_t mx, int16_t my);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_YAW_HPP
