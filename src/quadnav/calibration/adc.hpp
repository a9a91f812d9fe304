#pragma once
// The App. C model of every downlink value, both ways: SI -> counts (what the vehicle would
// send, for the simulator's raw stream) and counts -> SI (calibration). This is the ground
// side's one definition of the conversions; onboard/host_scaling.hpp and sensors/imu.hpp hold
// the same factors (docs/calibration.md, "Consistency").
//
//   gyro, accelerometer   counts = zero + value / scale, 10-bit, clipped to [0, 1023]
//   magnetometer          counts = F m + delta(u), 16-bit two's complement; delta is the
//                         App. C throttle polynomial, F the field in counts (arbitrary: the
//                         ground normalises, 9-1-3)
//   IR (Sharp)            counts = a / (d - b), the inverse of (9-1) d = a / IR + b
//   battery               counts = V / volts_per_count
//   RC                    ticks = min + u span (throttle), neutral + s span (sticks)

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace quadnav::calibration {

inline constexpr std::int32_t kAdcMaxCount = 1023;      // 10-bit ADC (table 8-2)
inline constexpr std::int32_t kMagMinCount = -32768;    // 16-bit two's complement (table 8-2)
inline constexpr std::int32_t kMagMaxCount = 32767;
inline constexpr std::int32_t kRcMaxTicks = 65535;      // 16-bit unsigned (table 8-2)

/// A value as the vehicle would send it; `clipped` when the SI value lay outside what the
/// format can carry (or was not finite: then the value is the low rail).
struct Counts {
  std::int32_t value{0};
  bool clipped{false};
  friend bool operator==(const Counts&, const Counts&) = default;
};

// ---------------------------------------------------------------------------------------------
// Linear 10-bit channels (gyro, accelerometer, battery).

/// nearbyint(zero + value / scale) clipped to [0, 1023]; the same rounding as
/// onboard::host::si_to_adc_counts.
Counts linear_to_counts(double value_si, double si_per_count, double zero_counts);
/// (counts - zero) * scale.
constexpr double linear_to_si(double counts, double si_per_count, double zero_counts) {
  return (counts - zero_counts) * si_per_count;
}

/// Axis k = 0, 1, 2 (x, y, z body FRD; a count above zero is a positive FRD rate / force).
Counts gyro_to_counts(const GyroCalibration& cal, int axis, double rate_rad_s);
double gyro_to_si(const GyroCalibration& cal, int axis, double counts);
Counts accel_to_counts(const AccelCalibration& cal, int axis, double specific_force_m_s2);
double accel_to_si(const AccelCalibration& cal, int axis, double counts);

Counts battery_to_counts(const BatteryCalibration& cal, double volts);
double battery_to_volts(const BatteryCalibration& cal, double counts);

// ---------------------------------------------------------------------------------------------
// IR: (9-1) and its inverse.

/// counts = a / (d - b), rounded, clipped to [0, 1023]. d <= b (at or behind the curve's pole)
/// gives the top rail, clipped.
Counts ir_distance_to_counts(const IrCurve& curve, double distance_m);
/// (9-1) corrected: d = a / IR + b. nullopt for IR <= 0 (no finite distance).
std::optional<double> ir_counts_to_distance(const IrCurve& curve, double counts);
/// The App. C mounting offset of a channel along its axis [m] (X 0.04, Y 0.04, Z 0.01).
double ir_lever_arm_m(const IrCalibration& cal, IrChannel channel);

// ---------------------------------------------------------------------------------------------
// Magnetometer (9-1-3, App. C).

/// delta(u) = c2 u^2 + c1 u + c0 [counts], poly = [c2, c1, c0].
constexpr double throttle_effect_counts(const std::array<double, 3>& poly, double throttle) {
  return (poly[0] * throttle + poly[1]) * throttle + poly[2];
}
Eigen::Vector3d throttle_effect_counts(const MagCalibration& cal, double throttle);

struct MagCounts {
  std::array<std::int32_t, 3> value{};
  std::array<bool, 3> clipped{};
  bool any_clipped() const { return clipped[0] || clipped[1] || clipped[2]; }
};
/// counts = nearbyint(F m + delta(u)), clipped to the int16 range. m is the field in units of
/// its magnitude (a unit vector for a normalised model); the motor effect is always added
/// (it is physics; throttle_correction only says whether the ground removes it).
MagCounts mag_to_counts(const MagCalibration& cal, const Eigen::Vector3d& field_body, double throttle);
/// counts - delta(u) when throttle_correction, else counts (9-1-3).
Eigen::Vector3d mag_corrected_counts(const MagCalibration& cal, const Eigen::Vector3d& counts, double throttle);
/// The unit vector (9-1-3: "normalised for each timestep"); nullopt for a zero or non-finite vector.
std::optional<Eigen::Vector3d> normalised(const Eigen::Vector3d& v);

// ---------------------------------------------------------------------------------------------
// Radio-control channels.

/// Throttle u in [0, 1] from PPM ticks: (ticks - min) / span, saturated.
double rc_ticks_to_throttle(const RcCalibration& cal, double ticks);
Counts throttle_to_rc_ticks(const RcCalibration& cal, double throttle);
/// Stick in [-1, 1]: (ticks - neutral) / span, saturated.
double rc_ticks_to_stick(const RcCalibration& cal, double ticks);
Counts stick_to_rc_ticks(const RcCalibration& cal, double stick);
constexpr double rc_ticks_to_pulse_s(const RcCalibration& cal, double ticks) { return ticks * cal.tick_s; }

// ---------------------------------------------------------------------------------------------
// A whole downlink pack from SI values (the simulator's raw stream).

struct SiSample {
  std::optional<Eigen::Vector3d> rate_body_rad_s;           // gyro output (truth + bias + noise)
  std::optional<Eigen::Vector3d> specific_force_body_m_s2;  // accelerometer output
  std::optional<Eigen::Vector3d> mag_body;                  // field in units of its magnitude
  std::array<std::optional<double>, kIrChannelCount> ir_distance_m;  // from each sensor's mounting point
  std::optional<double> battery_v;
  std::optional<double> throttle;                    // [0, 1]; also drives the magnetometer effect (0 if absent)
  std::optional<std::array<double, 3>> sticks;       // roll, pitch, yaw in [-1, 1]
};

/// Counts of table 8-2 addresses 0..19. present: the SI value was given; clipped: it did not fit.
struct RawCounts {
  std::array<std::int32_t, telemetry::kAddressCount> value{};
  std::uint32_t present_mask{0};
  std::uint32_t clipped_mask{0};
  bool has(int address) const { return ((present_mask >> address) & 1U) != 0; }
  bool clipped(int address) const { return ((clipped_mask >> address) & 1U) != 0; }
};

/// Every given SI value through its App. C model. Zero counts and scales from `config`.
RawCounts to_raw_counts(const SiSample& sample, const CalibrationConfig& config);

}  // namespace quadnav::calibration
