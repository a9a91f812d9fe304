#pragma once
// All sensors of the vehicle, each on its own integer-microsecond schedule and with its own
// random stream, behind one call per simulation step.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/math/room.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/sensor_sample.hpp"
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

/// What only a simulation knows of a sample: the wall each IR ray really hit, and the sensors'
/// true biases at the latest sample (for truth.csv).
struct SampleTruth {
  std::array<std::optional<math::Wall>, math::kIrSensorCount> ir_wall{};
  Eigen::Vector3d gyro_bias_rad_s{0.0, 0.0, 0.0};
  Eigen::Vector3d acc_bias_m_s2{0.0, 0.0, 0.0};
};

/// A simulated sample: the record a log holds (records::SensorSample; the magnetometer in units
/// of the field's magnitude, unit length when normalising) and the truth beside it.
struct SimulatedSample {
  records::SensorSample measured;
  SampleTruth truth;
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
  void sample(std::uint64_t time_us, const SensorTruth& truth, SimulatedSample& out);

  /// Earliest time at which some enabled sensor is due next (call sample() then for exact timing).
  std::uint64_t next_sample_time_us() const;

  const SensorConfig& config() const { return config_; }
  Eigen::Vector3d gyro_bias_rad_s() const { return gyro_.bias_rad_s(); }
  Eigen::Vector3d acc_bias_m_s2() const { return accel_.bias_m_s2(); }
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

/// The sensors' part of a log's metadata (docs/log-format.md): the room, the magnetometer (unit
/// "norm", its reference field), the gyro and accelerometer rates, and each enabled IR ranger's
/// type, range, rate, mounting point and noise.
void describe(const SensorConfig& config, records::LogMetadata& meta);

}  // namespace quadnav::sensors
