// Steady-state fixed-point Kalman filter for roll or pitch, thesis (8-3)..(8-5).
//
// One filter per axis; states: the angle and the gyro bias. dt is set to 1: the angle is kept
// in "angle units" = one gyro count integrated over one filter step, i.e.
//   roll:  1 unit = dt * 720*pi/(457*180) rad = 7.2066e-5 rad (0.004129 deg), dt = 2620.8 us
//   pitch: 1 unit = dt * 720*pi/(437*180) rad = 7.5364e-5 rad (0.004318 deg)
// and the accelerometer measurement is scaled into the same unit by C (8-4). The derivation,
// and why C is not the printed -/+100, is in docs/onboard.md.
//
// Fixed-point formats (CMSIS style), all integers:
//   angle_q8  int32  Q8 angle units,   |angle| <= angle_limit * 2^8  (< 2^23)
//   bias_q24  int32  Q24 gyro counts,  |bias|  <= bias_limit * 2^24  (bias_limit <= 127)
//   rate input   int16 gyro counts minus the static ADC zero, any int16 accepted
//   acc input    int16 accelerometer counts minus the static ADC zero, saturated to [-1023, 1023]
//   gains        K1 = angle_gain_q16 / 2^16 and K2 = bias_gain_q32 / 2^32, any int16
// The innovation e = angle - C*A is rounded to whole angle units and saturated to int16
// (+/-32767 units, 135 deg) before the gains, so both corrections are 16x16 -> 32 products
// and every shift is a whole number of bytes (the AVR has no barrel shifter).
// Saturation: the predicted angle, the measurement C*A and the corrected angle are clamped to
// +/-angle_limit (the "bounded angles" of section 8-2); the bias is clamped to +/-bias_limit.
// Rounding: every right shift rounds to nearest, halves toward +infinity.
// Overflow: none for any input and any int16 gains when attitude_params_check() passes; the
// bounds are in the comments of attitude_axis_update and the int64 shadow test checks them.
#ifndef QUADNAV_ONBOARD_ATTITUDE_FILTER_HPP
#define QUADNAV_ONBOARD_ATTITUDE_FILTER_HPP

#include <stdint.h>

#include "quadnav/onboard/fixed.hpp"
#include "quadnav/onboard/status.hpp"

namespace quadnav {
namespace onboard {

// Constant model of one axis. Defaults: roll (gyro X, accelerometer Y, C < 0), App. C factors
// at the 381.56-Hz filter rate; pitch_axis_params() gives the pitch defaults.
struct AttitudeAxisParams {
  int16_t measurement_gain_q7{-17762};  // C (8-4), angle units per acc count, Q7 (-138.76)
  int16_t angle_gain_q16{-164};         // K(1) (8-5) = -164/2^16 = -1/399.6 (thesis -1/400)
  int16_t bias_gain_q32{1074};          // K(2) (8-5) = 1074/2^32 = 1/3.999e6 (thesis 1/4e6)
  int16_t angle_limit{21796};           // |angle| bound [angle units] = pi/2 for roll
  int16_t bias_limit{127};              // |bias| bound [gyro counts], at most 127
  int16_t bam_per_unit_q15{24631};      // binary angle (65536 = 2 pi) per angle unit, Q15
};

// Pitch: gyro Y (437 steps per 720 deg/s), accelerometer X, C > 0 (8-2b).
constexpr AttitudeAxisParams pitch_axis_params() {
  return AttitudeAxisParams{16984, -164, 1074, 20842, 127, 25758};
}
constexpr AttitudeAxisParams roll_axis_params() { return AttitudeAxisParams{}; }

struct AttitudeAxisState {
  int32_t angle_q8{0};  // phi or theta, Q8 angle units
  int32_t bias_q24{0};  // lambda_p or lambda_q, Q24 gyro counts per filter step
};

// Checks the ranges the overflow proof needs.
ParamStatus attitude_params_check(const AttitudeAxisParams& params);

// One filter step: predict (8-3), measure (8-4), correct (8-5). The caller feeds the
// gyro and accelerometer counts with the static ADC zero removed, signed along body FRD.
void attitude_axis_step(const AttitudeAxisParams& params, AttitudeAxisState& state,
                        int16_t rate_counts, int16_t acc_counts);

// Angle rounded to whole angle units (saturated to int16; always in range for valid params).
inline int16_t attitude_angle_units(const AttitudeAxisState& state) {
  return sat16(shift_round<8>(state.angle_q8));
}

// Bias-corrected rate p_m - lambda in gyro counts, saturated to int16.
inline int16_t attitude_corrected_rate(const AttitudeAxisState& state, int16_t rate_counts) {
  return sat16(int32_t{rate_counts} - shift_round<24>(state.bias_q24));
}

// Angle units -> binary angle (65536 = one turn), for the sin/cos tables. Rounded, wrapped.
// Overflow: |units * bam_per_unit_q15| <= 2^30, so doubling it (Q15 -> Q16) fits int32.
inline int16_t attitude_units_to_bam(const AttitudeAxisParams& params, int16_t units) {
  return wrap16(shift_round<16>(mul16(units, params.bam_per_unit_q15) * 2));
}

// The step written once for any accumulator type W: int32_t on the target, and in the host
// tests a checked int64 shadow that fails if any intermediate leaves the int32 range.
template <typename W>
inline void attitude_axis_update(const AttitudeAxisParams& params, W& angle_q8, W& bias_q24,
                                 int16_t rate_counts, int16_t acc_counts) {
  // Bounds (B = angle_limit <= 32767, L = bias_limit <= 127):
  //   |angle_q8| <= B*2^8 < 2^23, |bias_q24| <= L*2^24 <= 2^31 - 2^24.
  const W angle_lim = W(int32_t{params.angle_limit}) * W(256);
  const W bias_lim = W(int32_t{params.bias_limit}) * W(16777216);
  // (8-3) with dt = 1: angle += p_m - lambda. |pred| < 2^23 + 2^23 + 2^15 before the clamp.
  W pred = angle_q8 + W(int32_t{rate_counts} * 256) - shift_round<16>(bias_q24);
  pred = clamp(pred, -angle_lim, angle_lim);
  // (8-4) phi_m = C * A_ym: Q7 * counts * 2 = Q8. |C*A*2| <= 2^15 * 1023 * 2 < 2^26.
  const int16_t acc = clamp<int16_t>(acc_counts, -1023, 1023);
  W meas = W(mul16(params.measurement_gain_q7, acc) * 2);
  meas = clamp(meas, -angle_lim, angle_lim);
  // (8-5): one innovation for both rows, in whole angle units; |e| <= 2*B*2^8 < 2^24 before
  // the rounding, saturated to int16 after it.
  const int16_t e = sat16(static_cast<int32_t>(shift_round<8>(pred - meas)));
  // Row 1: angle += K1*e in Q8: e * angle_gain_q16 / 2^8. |e*k| <= 2^30, the sum < 2^24.
  angle_q8 = clamp(pred + shift_round<8>(W(mul16(e, params.angle_gain_q16))),
                   -angle_lim, angle_lim);
  // Row 2: lambda += K2*e in Q24: e * bias_gain_q32 / 2^8. |e*k| <= 2^30, so the correction is
  // below 2^22 and the sum below L*2^24 + 2^22 < 2^31.
  bias_q24 = clamp(bias_q24 + shift_round<8>(W(mul16(e, params.bias_gain_q32))),
                   -bias_lim, bias_lim);
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_ATTITUDE_FILTER_HPP
