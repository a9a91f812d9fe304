// HOST ONLY (double, <cmath>): never included by the onboard sources or the AVR build.
// The App. C scale factors, the derivation of the onboard integer parameters from them, and
// the conversions a simulator needs around the onboard code: SI sensor values to ADC counts
// (10-bit, clipped) and PWM compare values to motor voltage. docs/onboard.md derives the
// formulas; the tests check that the integer defaults in attitude_filter.hpp follow from here.
#ifndef QUADNAV_ONBOARD_HOST_SCALING_HPP
#define QUADNAV_ONBOARD_HOST_SCALING_HPP

#include <stdint.h>

#include <cmath>

#include "quadnav/onboard/attitude_filter.hpp"

namespace quadnav {
namespace onboard {
namespace host {

constexpr double kPi = 3.14159265358979323846;

struct AppCScale {
  double gyro_x_rad_s_per_count{720.0 * kPi / (457.0 * 180.0)};  // App. C
  double gyro_y_rad_s_per_count{720.0 * kPi / (437.0 * 180.0)};  // App. C
  double gyro_z_rad_s_per_count{720.0 * kPi / (696.0 * 180.0)};  // App. C
  double acc_m_s2_per_count{9.8065 / 100.0};                     // App. C, all three axes
  double gravity_m_s2{9.8065};                                    // g of the App. C calibration
  double filter_dt_s{2620.8e-6};  // 24 conversions of 13.65 ADC clocks at 125 kHz (Table 8-1)
};

// One filter angle unit: one gyro count integrated over one filter step (dt set to 1).
inline double roll_unit_rad(const AppCScale& s) { return s.filter_dt_s * s.gyro_x_rad_s_per_count; }
inline double pitch_unit_rad(const AppCScale& s) { return s.filter_dt_s * s.gyro_y_rad_s_per_count; }

// C of (8-4) in angle units per accelerometer count: (8-2) phi = -A_y/g, theta = A_x/g.
inline double roll_measurement_gain(const AppCScale& s) {
  return -(s.acc_m_s2_per_count / s.gravity_m_s2) / roll_unit_rad(s);
}
inline double pitch_measurement_gain(const AppCScale& s) {
  return (s.acc_m_s2_per_count / s.gravity_m_s2) / pitch_unit_rad(s);
}

inline int16_t round_i16(double v) { return static_cast<int16_t>(std::lround(v)); }

// The integer parameters of one axis from its unit, C and the thesis gains.
inline AttitudeAxisParams derive_axis_params(double unit_rad, double measurement_gain,
                                             double k_angle = -1.0 / 400.0,
                                             double k_bias = 1.0 / 4.0e6,
                                             double angle_limit_rad = kPi / 2.0) {
  AttitudeAxisParams p;
  p.measurement_gain_q7 = round_i16(measurement_gain * 128.0);
  p.angle_gain_q16 = round_i16(k_angle * 65536.0);
  p.bias_gain_q32 = round_i16(k_bias * 4294967296.0);
  p.angle_limit = static_cast<int16_t>(std::floor(angle_limit_rad / unit_rad));
  p.bias_limit = 127;
  p.bam_per_unit_q15 = round_i16(unit_rad * 65536.0 / (2.0 * kPi) * 32768.0);
  return p;
}
inline AttitudeAxisParams derive_roll_params(const AppCScale& s) {
  return derive_axis_params(roll_unit_rad(s), roll_measurement_gain(s));
}
inline AttitudeAxisParams derive_pitch_params(const AppCScale& s) {
  return derive_axis_params(pitch_unit_rad(s), pitch_measurement_gain(s));
}

// A sensor value in SI to a 10-bit ADC reading: zero + value / scale, rounded, clipped to
// [0, 1023].
inline uint16_t si_to_adc_counts(double value_si, double si_per_count, uint16_t zero_counts) {
  const double c = std::nearbyint(static_cast<double>(zero_counts) + value_si / si_per_count);
  return static_cast<uint16_t>(c < 0.0 ? 0.0 : (c > 1023.0 ? 1023.0 : c));
}

// Conversions of onboard outputs back to SI, for logging.
inline double angle_units_to_rad(int32_t units, double unit_rad) { return units * unit_rad; }
inline double bam_to_rad(int32_t bam) { return bam * (kPi / 32768.0); }

// PWM compare value to the average motor voltage (duty cycle times battery voltage).
inline double pwm_to_voltage(uint16_t pwm, int16_t pwm_max, double battery_v) {
  return battery_v * static_cast<double>(pwm) / static_cast<double>(pwm_max);
}

}  // namespace host
}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_HOST_SCALING_HPP
