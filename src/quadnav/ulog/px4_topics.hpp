#pragma once
// PX4's units and enumerations that both directions use: `quadnav import ulog` (px4_import) and
// `quadnav export --ulog` (px4_export), so that the export inverts the import's conversions
// exactly (docs/log-format.md, "Importing a PX4 ULog", "Exporting a ULog"). PX4's frames are
// quadnav's (body FRD, earth NED; vehicle_attitude.q is q_ned_body, w first): no rotation either way.

#include <cstdint>
#include <limits>

#include "quadnav/math/room.hpp"

namespace quadnav::ulog::px4 {

/// PX4 logs the magnetic field in gauss (magnetometer_ga); 1 G = 1e-4 T = 100 uT.
inline constexpr double kMicroteslaPerGauss = 100.0;

/// sensor_combined's relative time (int32_t us) of a sensor that has no sample in the message
/// (PX4's sensor_combined.msg RELATIVE_TIMESTAMP_INVALID).
inline constexpr std::int64_t kRelativeTimestampInvalid = std::numeric_limits<std::int32_t>::max();

/// distance_sensor.orientation: MAV_SENSOR_ORIENTATION of the sensor's line of sight (PX4's
/// distance_sensor.msg ROTATION_*_FACING).
inline constexpr int kRotationForwardFacing = 0;
inline constexpr int kRotationRightFacing = 2;
inline constexpr int kRotationBackwardFacing = 4;
inline constexpr int kRotationLeftFacing = 6;
inline constexpr int kRotationUpwardFacing = 24;
inline constexpr int kRotationDownwardFacing = 25;

/// distance_sensor.type (MAV_DISTANCE_SENSOR): laser, ultrasound, infrared, radar.
inline constexpr int kDistanceSensorInfrared = 2;
inline constexpr const char* kDistanceSensorTypes[] = {"laser", "ultrasound", "infrared", "radar"};

/// distance_sensor.signal_quality when the sensor does not say (0 is an invalid reading).
inline constexpr int kSignalQualityUnknown = -1;

/// The orientation of an IR ranger's line of sight (math::ir_axis_body: X1 +x, X2 -x, Y1 +y,
/// Y2 -y, Z1 +z, Z2 -z in body FRD): forward, backward, right, left, downward, upward.
constexpr int distance_orientation(math::IrSensor sensor) {
  switch (sensor) {
    case math::IrSensor::kX1: return kRotationForwardFacing;
    case math::IrSensor::kX2: return kRotationBackwardFacing;
    case math::IrSensor::kY1: return kRotationRightFacing;
    case math::IrSensor::kY2: return kRotationLeftFacing;
    case math::IrSensor::kZ1: return kRotationDownwardFacing;
    case math::IrSensor::kZ2: return kRotationUpwardFacing;
  }
  return kRotationForwardFacing;
}

/// The info key (char[]) in which `quadnav export --ulog` names the unit of
/// vehicle_magnetometer.magnetometer_ga when the log's magnetometer is not in uT (normalised, raw
/// counts): the values are written as they are, and `quadnav import ulog` reads them back in it.
inline constexpr const char* kMagUnitInfo = "quadnav_mag_unit";

/// PX4's MAV_TYPE parameter of a quadrotor (MAVLink MAV_TYPE_QUADROTOR), which Flight Review
/// names in its title.
inline constexpr std::int32_t kMavTypeQuadrotor = 2;

}  // namespace quadnav::ulog::px4
