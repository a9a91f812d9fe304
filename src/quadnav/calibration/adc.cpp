#include "quadnav/calibration/adc.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace quadnav::calibration {
namespace {

// Rounds (default rounding mode: half to even, as onboard::host::si_to_adc_counts) and clips.
Counts round_clip(double raw, std::int32_t lo, std::int32_t hi) {
  if (std::isnan(raw)) return {lo, true};
  const double c = std::nearbyint(raw);
  if (c < static_cast<double>(lo)) return {lo, true};
  if (c > static_cast<double>(hi)) return {hi, true};
  return {static_cast<std::int32_t>(c), false};
}

std::size_t idx(int axis) {
  assert(axis >= 0 && axis < 3);
  return static_cast<std::size_t>(axis);
}

}  // namespace

Counts linear_to_counts(double value_si, double si_per_count, double zero_counts) {
  return round_clip(zero_counts + value_si / si_per_count, 0, kAdcMaxCount);
}

Counts gyro_to_counts(const GyroCalibration& cal, int axis, double rate_rad_s) {
  return linear_to_counts(rate_rad_s, cal.scale_rad_s_per_count[idx(axis)], cal.zero_counts[idx(axis)]);
}

double gyro_to_si(const GyroCalibration& cal, int axis, double counts) {
  return linear_to_si(counts, cal.scale_rad_s_per_count[idx(axis)], cal.zero_counts[idx(axis)]);  // 9-1-1
}

Counts accel_to_counts(const AccelCalibration& cal, int axis, double specific_force_m_s2) {
  return linear_to_counts(specific_force_m_s2, cal.scale_m_s2_per_count[idx(axis)], cal.zero_counts[idx(axis)]);
}

double accel_to_si(const AccelCalibration& cal, int axis, double counts) {
  return linear_to_si(counts, cal.scale_m_s2_per_count[idx(axis)], cal.zero_counts[idx(axis)]);  // 9-1-2
}

Counts battery_to_counts(const BatteryCalibration& cal, double volts) {
  return linear_to_counts(volts, cal.volts_per_count, 0.0);
}

double battery_to_volts(const BatteryCalibration& cal, double counts) { return counts * cal.volts_per_count; }

Counts ir_distance_to_counts(const IrCurve& curve, double distance_m) {
  if (std::isnan(distance_m)) return {0, true};
  const double denom = distance_m - curve.b_m;
  if (!(denom > 0.0)) return {kAdcMaxCount, true};
  return round_clip(curve.a_count_m / denom, 0, kAdcMaxCount);  // inverse of (9-1)
}

std::optional<double> ir_counts_to_distance(const IrCurve& curve, double counts) {
  if (!(counts > 0.0) || !std::isfinite(counts)) return std::nullopt;
  return curve.a_count_m / counts + curve.b_m;  // (9-1), corrected form
}

double ir_lever_arm_m(const IrCalibration& cal, IrChannel channel) {
  switch (channel) {
    case IrChannel::kX1:
    case IrChannel::kX2: return cal.offset_x_m;
    case IrChannel::kY1:
    case IrChannel::kY2: return cal.offset_y_m;
    case IrChannel::kZ1:
    case IrChannel::kZ2: return cal.offset_z_m;
  }
  return 0.0;
}

Eigen::Vector3d throttle_effect_counts(const MagCalibration& cal, double throttle) {
  return {throttle_effect_counts(cal.throttle_poly_counts[0], throttle),
          throttle_effect_counts(cal.throttle_poly_counts[1], throttle),
          throttle_effect_counts(cal.throttle_poly_counts[2], throttle)};
}

MagCounts mag_to_counts(const MagCalibration& cal, const Eigen::Vector3d& field_body, double throttle) {
  const Eigen::Vector3d raw = cal.field_counts * field_body + throttle_effect_counts(cal, throttle);
  MagCounts out;
  for (int k = 0; k < 3; ++k) {
    const Counts c = round_clip(raw(k), kMagMinCount, kMagMaxCount);
    out.value[idx(k)] = c.value;
    out.clipped[idx(k)] = c.clipped;
  }
  return out;
}

Eigen::Vector3d mag_corrected_counts(const MagCalibration& cal, const Eigen::Vector3d& counts, double throttle) {
  if (!cal.throttle_correction) return counts;
  return counts - throttle_effect_counts(cal, throttle);  // 9-1-3
}

std::optional<Eigen::Vector3d> normalised(const Eigen::Vector3d& v) {
  const double n = v.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return std::nullopt;
  return Eigen::Vector3d(v / n);
}

double rc_ticks_to_throttle(const RcCalibration& cal, double ticks) {
  return std::clamp((ticks - cal.throttle_min_ticks) / cal.throttle_span_ticks, 0.0, 1.0);
}

Counts throttle_to_rc_ticks(const RcCalibration& cal, double throttle) {
  Counts c = round_clip(cal.throttle_min_ticks + throttle * cal.throttle_span_ticks, 0, kRcMaxTicks);
  c.clipped = c.clipped || !(throttle >= 0.0 && throttle <= 1.0);
  return c;
}

double rc_ticks_to_stick(const RcCalibration& cal, double ticks) {
  return std::clamp((ticks - cal.neutral_ticks) / cal.stick_span_ticks, -1.0, 1.0);
}

Counts stick_to_rc_ticks(const RcCalibration& cal, double stick) {
  Counts c = round_clip(cal.neutral_ticks + stick * cal.stick_span_ticks, 0, kRcMaxTicks);
  c.clipped = c.clipped || !(stick >= -1.0 && stick <= 1.0);
  return c;
}

RawCounts to_raw_counts(const SiSample& s, const CalibrationConfig& config) {
  using namespace telemetry;
  RawCounts out;
  auto put = [&out](int address, const Counts& c) {
    out.value[static_cast<std::size_t>(address)] = c.value;
    out.present_mask |= 1U << address;
    if (c.clipped) out.clipped_mask |= 1U << address;
  };
  if (s.specific_force_body_m_s2) {
    for (int k = 0; k < 3; ++k) put(kAccX + k, accel_to_counts(config.accelerometer, k, (*s.specific_force_body_m_s2)(k)));
  }
  const double throttle = s.throttle.value_or(0.0);
  if (s.mag_body) {
    const MagCounts m = mag_to_counts(config.magnetometer, *s.mag_body, std::clamp(throttle, 0.0, 1.0));
    for (int k = 0; k < 3; ++k) put(kMagX + k, Counts{m.value[idx(k)], m.clipped[idx(k)]});
  }
  for (int k = 0; k < kIrChannelCount; ++k) {
    const auto& d = s.ir_distance_m[static_cast<std::size_t>(k)];
    if (d) put(kIrX1 + k, ir_distance_to_counts(config.ir.params(static_cast<IrChannel>(k)).curve, *d));
  }
  if (s.rate_body_rad_s) {
    for (int k = 0; k < 3; ++k) put(kGyroX + k, gyro_to_counts(config.gyro, k, (*s.rate_body_rad_s)(k)));
  }
  if (s.battery_v) put(kBattery, battery_to_counts(config.battery, *s.battery_v));
  if (s.throttle) put(kRcThrottle, throttle_to_rc_ticks(config.rc, *s.throttle));
  if (s.sticks) {
    for (int k = 0; k < 3; ++k) put(kRcRoll + k, stick_to_rc_ticks(config.rc, (*s.sticks)[idx(k)]));
  }
  return out;
}

}  // namespace quadnav::calibration
