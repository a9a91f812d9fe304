#pragma once
// The sensor sample: what the sensors of the vehicle report at one instant, the one record that
// the sensor models write (sensors::SensorSuite), the calibration produces (raw counts -> SI), a
// sensors.csv row holds, and the filters read (offline and in the loop). A group is empty when
// that sensor did not sample then (or, for an IR ranger, had no valid reading).
//
// Units and frames (docs/conventions.md): body FRD axes; the gyro in rad/s, the accelerometer's
// specific force (5-4) in m/s^2, the magnetometer in the unit its log declares
// (LogMetadata::magnetometer.unit; "norm": normalised to unit length, 5-3-3), IR ranges in m.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"

namespace quadnav::records {

inline constexpr std::size_t kIrCount = static_cast<std::size_t>(math::kIrSensorCount);

struct SensorSample {
  std::uint64_t time_us{0};
  std::optional<Eigen::Vector3d> gyro_rad_s;
  std::optional<Eigen::Vector3d> acc_m_s2;
  std::optional<Eigen::Vector3d> mag;  // the log's unit; unit length when normalised
  std::array<std::optional<double>, kIrCount> ir_m{};  // X1, X2, Y1, Y2, Z1, Z2 (math::IrSensor)
  std::size_t line{0};  // 1-based sensors.csv line it was read from; 0 when not read from a file

  friend bool operator==(const SensorSample&, const SensorSample&) = default;

  /// True if any sensor produced a value (a sensors.csv row is written only then).
  bool any() const {
    if (gyro_rad_s || acc_m_s2 || mag) return true;
    for (const auto& r : ir_m) {
      if (r) return true;
    }
    return false;
  }
};

/// "x1" ... "z2": the IR sensor's name as it appears in column names (ir_x1_m, nis_ir_x1, ...).
std::string ir_column_stem(std::size_t sensor_index);

}  // namespace quadnav::records
