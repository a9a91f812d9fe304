#pragma once
// Calibration constants of the ground side (thesis 9-1, App. C) and their YAML loader.
//
// One struct holds every constant that turns the downlink's raw counts (table 8-2) into SI
// values and back: scale factors and zero offsets of the gyroscopes and accelerometers, the
// magnetometer throttle polynomials, the Sharp IR curves (9-1) per sensor type, the IR
// preprocessing windows, the lever arms, the static-segment detector and the test room. The
// in-class defaults are the App. C values; where App. C is silent the default is our choice and
// docs/calibration.md says so. Angles are radians here, degrees in the YAML file.

#include <array>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>

#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::io {
class ConfigNode;
}

namespace quadnav::calibration {

/// The Sharp rangers of the vehicle (7-3-6, table 7-2).
enum class IrType : int { kGp2y0a02yk = 0, kGp2y0a700k0f = 1 };
inline constexpr int kIrTypeCount = 2;

/// YAML / report name of a type: "gp2y0a02yk", "gp2y0a700k0f".
std::string_view ir_type_name(IrType type);

/// The six IR channels of table 8-2 (addresses 6..11), in address order. The names follow the
/// sensing conventions: X1 +x_body, X2 -x_body, Y1 +y_body, Y2 -y_body, Z1 down, Z2 up (or, on
/// the real vehicle, the second downward sensor: IrCalibration::downward_pair).
enum class IrChannel : int { kX1 = 0, kX2, kY1, kY2, kZ1, kZ2 };
inline constexpr int kIrChannelCount = 6;

/// "x1" ... "z2" (the suffix of the raw.csv and sensors.csv column names).
std::string_view ir_channel_name(IrChannel channel);

/// The inverse-distance curve of a Sharp sensor, (9-1) in its corrected form
///   d = a / IR + b      (IR in ADC counts, d in metres)
/// The thesis prints d = 1 / (a IR) + b; with App. C's a that would give distances of ~1e-5 m
/// (docs/calibration.md, "Deviations").
struct IrCurve {
  double a_count_m{905.65};  // App. C GP2Y0A0700 coefficient a [count m]
  double b_m{-0.015};        // App. C GP2Y0A0700 coefficient b [m]
  friend bool operator==(const IrCurve&, const IrCurve&) = default;
};

/// Curve, usable range and preprocessing windows of one sensor type.
struct IrTypeParams {
  IrCurve curve;
  double min_range_m{1.00};      // table 7-2
  double max_range_m{5.50};      // table 7-2
  double update_rate_hz{70.0};   // 5-4-1 (the interference model samples at this rate)
  // 9-1-4: maximum over the last n downlink samples (interference), then the median over the
  // last m maxima (spikes). The thesis gives no n, m; ours follow the sensor's refresh period
  // (docs/calibration.md, "IR preprocessing").
  int max_window{5};
  int median_window{5};
  // Added to every preprocessed range of this type. The running maximum picks the highest of
  // several noisy counts, i.e. the shortest range: it reads short by about one standard deviation
  // of the sensor's per-update range noise (docs/calibration.md). 0 = the thesis's pipeline.
  double bias_correction_m{0.0};
  friend bool operator==(const IrTypeParams&, const IrTypeParams&) = default;
};

struct GyroCalibration {
  // App. C "Gyro X/Y/Z calibration factor" (printed [rad/step]: rad/s per ADC step).
  std::array<double, 3> scale_rad_s_per_count{720.0 * std::numbers::pi / (457.0 * 180.0),
                                              720.0 * std::numbers::pi / (437.0 * 180.0),
                                              720.0 * std::numbers::pi / (696.0 * 180.0)};
  // Counts at zero rate: the 10-bit mid-scale null (onboard SensorZero); replaced by the
  // static-segment mean unless static_segment.mode is none.
  std::array<double, 3> zero_counts{512.0, 512.0, 512.0};
  friend bool operator==(const GyroCalibration&, const GyroCalibration&) = default;
};

struct AccelCalibration {
  // App. C "Accelerometer X/Y/Z calibration factor" = 9.8065/100 [m/s^2 per step].
  std::array<double, 3> scale_m_s2_per_count{9.8065 / 100.0, 9.8065 / 100.0, 9.8065 / 100.0};
  // Counts at zero specific force (so acc_z reads zero - 100 at rest and level); replaced by the
  // static-segment estimate unless static_segment.mode is none.
  std::array<double, 3> zero_counts{512.0, 512.0, 512.0};
  double gravity_m_s2{9.8065};  // g of the App. C factor (1 g = 100 counts)
  friend bool operator==(const AccelCalibration&, const AccelCalibration&) = default;
};

enum class StaticMode { kAuto, kRange, kNone };
std::string_view static_mode_name(StaticMode mode);

/// Where the gyro and accelerometer zeros are measured (9-1-1, 9-1-2: "a stationary measurement").
struct StaticSegmentConfig {
  StaticMode mode{StaticMode::kAuto};
  double t_start_s{0.0};  // mode range: the segment [t_start_s, t_end_s] of the log
  double t_end_s{0.0};
  // mode auto: the first run of windows of min_duration_s in which every gyro axis's standard
  // deviation is at most gyro_std_max_counts (and every accelerometer axis's at most
  // acc_std_max_counts), capped at max_duration_s.
  double min_duration_s{1.0};
  double max_duration_s{std::numeric_limits<double>::infinity()};
  double gyro_std_max_counts{1.5};
  double acc_std_max_counts{std::numeric_limits<double>::infinity()};
  // Attitude of the vehicle during the segment; the expected specific force (8-1) is removed
  // from the accelerometer means. Level by default.
  double roll_rad{0.0};
  double pitch_rad{0.0};
  friend bool operator==(const StaticSegmentConfig&, const StaticSegmentConfig&) = default;
};

struct MagCalibration {
  bool throttle_correction{true};  // 9-1-3
  // App. C "Magnetometer X/Y/Z thrust polynomial coefficients", per axis [c2, c1, c0]: the change
  // of the reading in counts is c2 u^2 + c1 u + c0 with u the throttle in [0, 1] (our reading of
  // the unlabelled App. C table: MATLAB polyfit order, u a fraction; docs/calibration.md).
  std::array<std::array<double, 3>, 3> throttle_poly_counts{{{-62.58, -3.63, -2.90},
                                                             {12.09, 21.90, 1.52},
                                                             {-125.71, -3.07, -3.30}}};
  double throttle_max_age_s{0.5};  // a magnetometer sample needs a throttle reading this recent
  // Counts of the unit field, for the SI -> counts direction only (the ground normalises, 9-1-3).
  // Not in the thesis: a MicroMag3 /256 reading of the earth's field is of this order.
  double field_counts{2000.0};
  friend bool operator==(const MagCalibration&, const MagCalibration&) = default;
};

/// The PPM channels as the input-capture timer measures them (onboard ControllerParams).
struct RcCalibration {
  double tick_s{0.5e-6};              // 16 MHz / 8
  double throttle_min_ticks{2000.0};  // stick at the bottom (1.0 ms) = throttle 0
  double throttle_span_ticks{2000.0}; // throttle 1 at min + span (2.0 ms)
  double neutral_ticks{3000.0};       // roll, pitch, yaw stick centre (1.5 ms)
  double stick_span_ticks{1000.0};    // |stick| = 1 at neutral +/- span
  friend bool operator==(const RcCalibration&, const RcCalibration&) = default;
};

struct BatteryCalibration {
  // Not in the thesis (no divider given): 15 V full scale on the 10-bit ADC, a placeholder.
  double volts_per_count{15.0 / 1023.0};
  friend bool operator==(const BatteryCalibration&, const BatteryCalibration&) = default;
};

struct IrCalibration {
  // App. C coefficients, table 7-2 ranges, 5-4-1 update rates.
  std::array<IrTypeParams, kIrTypeCount> types{{
      {{207.62, -0.0382}, 0.20, 1.50, 26.0, 7, 5, 0.0},  // GP2Y0A02YK
      {{905.65, -0.015}, 1.00, 5.50, 70.0, 5, 5, 0.0},   // GP2Y0A700K0F (App. C "GP2Y0A0700")
  }};
  // 7-3-6: five GP2Y0A700K0F and one GP2Y0A02YK; the upward sensor was not installed and both
  // downward sensors are on the Z channels. Which Z address carries which type is not in the
  // thesis: our choice.
  std::array<IrType, kIrChannelCount> channel_type{IrType::kGp2y0a700k0f, IrType::kGp2y0a700k0f,
                                                   IrType::kGp2y0a700k0f, IrType::kGp2y0a700k0f,
                                                   IrType::kGp2y0a700k0f, IrType::kGp2y0a02yk};
  // true: ir_z2 is the second DOWNWARD sensor, fused with ir_z1 into ir_z1_m (9-1-4) and
  // ir_z2_m is not written; false: ir_z2 looks up (ir_z2_m, ceiling), as in the simulations.
  bool downward_pair{true};
  double fuse_switch_m{1.0};  // 9-1-4: the GP2Y0A02YK below 1 m, the GP2Y0A700K0F above
  double max_gap_s{0.1};  // a longer gap in a channel restarts its windows
  // Lever arms (App. C): true adds the mounting offset to each range (range from the CoG, as the
  // thesis did for its filter without offsets); false leaves the range from the sensor, as the
  // project's estimator models the mounting point itself (full_filter ir_offsets_body_m).
  bool lever_arm_correction{false};
  double offset_x_m{0.04};  // App. C "X position horizontal IR sensors"
  double offset_y_m{0.04};  // App. C "Y position horizontal IR sensors"
  double offset_z_m{0.01};  // App. C "Z position vertical IR sensors"
  friend bool operator==(const IrCalibration&, const IrCalibration&) = default;

  const IrTypeParams& params(IrChannel c) const {
    return types[static_cast<std::size_t>(channel_type[static_cast<std::size_t>(c)])];
  }
};

inline math::Room app_c_room() {
  // App. C test room.
  return math::Room{4.05, 3.82, 2.56, math::deg_to_rad(87.0)};
}

struct CalibrationConfig {
  GyroCalibration gyro;
  AccelCalibration accelerometer;
  StaticSegmentConfig static_segment;
  MagCalibration magnetometer;
  RcCalibration rc;
  BatteryCalibration battery;
  IrCalibration ir;
  math::Room room{app_c_room()};

  friend bool operator==(const CalibrationConfig& a, const CalibrationConfig& b) {
    return a.gyro == b.gyro && a.accelerometer == b.accelerometer &&
           a.static_segment == b.static_segment && a.magnetometer == b.magnetometer &&
           a.rc == b.rc && a.battery == b.battery && a.ir == b.ir &&
           a.room.x_room_m == b.room.x_room_m && a.room.y_room_m == b.room.y_room_m &&
           a.room.z_room_m == b.room.z_room_m && a.room.psi_room_rad == b.room.psi_room_rad;
  }
};

/// Checks what the loader's per-key ranges cannot (cross-key rules); throws std::invalid_argument.
/// The loader calls it and reports a failure as an io::InputError naming the key.
void validate(const CalibrationConfig& config);

/// Reads a calibration file's root node. Every key is optional (the App. C default), except
/// static_segment.t_start_s / t_end_s in mode range; with require_every_key every key of the
/// template must be present (used to check configs/calibration.yaml). Unknown keys, wrong
/// types, non-finite or out-of-range values: io::InputError with the file, the key and the line.
CalibrationConfig load_calibration_config(const io::ConfigNode& root, bool require_every_key = false);
CalibrationConfig load_calibration_config_file(const std::string& path, bool require_every_key = false);
CalibrationConfig load_calibration_config_string(const std::string& text, const std::string& source_name,
                                                 bool require_every_key = false);

}  // namespace quadnav::calibration
