#pragma once
// All sensors of the vehicle, each on its own integer-microsecond schedule and with its own
// random stream, behind one call per simulation step.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/math/room.hpp"
#include "quadnav/sensors/imu.hpp"
#include "quadnav/sensors/ir_range.hpp"
#include "quadnav/sensors/magnetometer.hpp"
#include "quadnav/sensors/random.hpp"

namespace quadnav::sensors {

struct SensorConfig {
  math::Room room{};  // App. A-2
  GyroConfig gyro{};
  AccelConfig accel{};
  MagConfig mag{};
  std::array<IrConfig, math::kIrSensorCount> ir{
      default_ir_config(math::IrSensor::kX1), default_ir_config(math::IrSensor::kX2),
      default_ir_config(math::IrSensor::kY1), default_ir_config(math::IrSensor::kY2),
      default_ir_config(math::IrSensor::kZ1), default_ir_config(math::IrSensor::kZ2)};
};

/// Throws std::invalid_argument naming the first bad field (e.g. "sensors.ir.Z1.channel.rate_hz").
void validate(const SensorConfig& config);

/// What the sensors see of the true state at one instant.
struct SensorTruth {
  Eigen::Vector3d position_ned_m{0.0, 0.0, 0.0};
  Eigen::Vector3d velocity_body_m_s{0.0, 0.0, 0.0};  // not used by the current models
  Eigen::Quaterniond q_ned_body{1.0, 0.0, 0.0, 0.0};
  Eigen::Vector3d rate_body_rad_s{0.0, 0.0, 0.0};
  Eigen::Vector3d specific_force_body_m_s2{0.0, 0.0, -kGravity_m_s2};  // (5-4), see specific_force_body_m_s2
};

/// The sensors' output at one instant: a group is empty when it did not sample (or, for an IR
/// range, when it was out of range). The true biases are always filled (for truth.csv).
struct SensorSample {
  std::uint64_t time_us{0};
  std::optional<Eigen::Vector3d> gyro_rad_s;
  std::optional<Eigen::Vector3d> acc_m_s2;
  std::optional<Eigen::Vector3d> mag_norm;  // unit-less, unit length when normalising
  std::array<std::optional<double>, math::kIrSensorCount> ir_m{};
  std::array<std::optional<math::Wall>, math::kIrSensorCount> ir_wall{};  // truth: wall hit
  Eigen::Vector3d gyro_bias_rad_s{0.0, 0.0, 0.0};  // true bias at the latest gyro sample
  Eigen::Vector3d acc_bias_m_s2{0.0, 0.0, 0.0};    // true bias at the latest accelerometer sample

  /// True if any sensor produced a value (a sensors.csv row is written only then).
  bool any() const;
};

/// Random stream index of each model: stream i of the suite is make_generator(seed, i).
enum class Stream : int {
  kGyro = 0, kAccel = 1, kMag = 2,
  kIrX1 = 3,          // ... kIrX1 + 5 for Z2
  kIrNearX1 = 9,      // the short-range sensor of a fused pair, ... + 5 for Z2
  kCount = 15,
};

class SensorSuite {
 public:
  /// Validates the config (std::invalid_argument) and seeds one generator per stream.
  SensorSuite(const SensorConfig& config, std::uint64_t seed);

  /// Samples every enabled sensor that is due at time_us (time must not decrease). Overwrites `out`.
  void sample(std::uint64_t time_us, const SensorTruth& truth, SensorSample& out);

  /// Earliest time at which some enabled sensor is due next (call sample() then for exact timing).
  std::uint64_t next_sample_time_us() const;

  const SensorConfig& config() const { return config_; }
  const Eigen::Vector3d& gyro_bias_rad_s() const { return gyro_.bias_rad_s(); }
  const Eigen::Vector3d& acc_bias_m_s2() const { return accel_.bias_m_s2(); }
  const Eigen::Vector3d& magnetic_reference_ned() const { return mag_.reference_ned(); }
  /// Ticks skipped because sample() was called more slowly than a sensor's rate, all sensors.
  std::uint64_t ticks_missed() const;

 private:
  SensorConfig config_;
  GyroModel gyro_;
  AccelModel accel_;
  MagnetometerModel mag_;
  std::vector<IrRangeModel> ir_;
  std::array<Generator, static_cast<int>(Stream::kCount)> streams_;
};

// ---------------------------------------------------------------------------------------------
// sensors.csv (docs/sensors.md, design "Files"): t_s, gyro_{x,y,z}_rad_s, acc_{x,y,z}_m_s2,
// mag_{x,y,z}_norm, ir_{x1,x2,y1,y2,z1,z2}_m; an empty optional is an empty cell.

struct CsvCell {
  std::string_view column;
  std::optional<double> value;
};

inline constexpr std::array<std::string_view, 16> kSensorCsvColumns{
    "t_s",          "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s", "acc_x_m_s2",
    "acc_y_m_s2",   "acc_z_m_s2",   "mag_x_norm",   "mag_y_norm",   "mag_z_norm",
    "ir_x1_m",      "ir_x2_m",      "ir_y1_m",      "ir_y2_m",      "ir_z1_m",
    "ir_z2_m"};

/// The columns of the enabled sensors, in kSensorCsvColumns order (t_s first).
std::vector<std::string_view> sensors_csv_columns(const SensorConfig& config);

/// One sensors.csv row with exactly the columns of sensors_csv_columns(config).
std::vector<CsvCell> sensors_csv_row(const SensorSample& sample, const SensorConfig& config);

/// The true biases for truth.csv: gyro_bias_{x,y,z}_rad_s, acc_bias_{x,y,z}_m_s2.
std::array<CsvCell, 6> truth_bias_csv_row(const SensorSample& sample);

}  // namespace quadnav::sensors
