#pragma once
// Sensor faults and sensor limits (docs/reliability.md, "Faults"): a stage after the sensor
// models that the simulator applies to each SimulatedSample, with its own random stream, so that a
// fault-free scenario gives the same flight bit for bit with or without the stage.
//
// Sample faults change or remove values (IR dead / stuck / spikes / out of range, magnetometer
// disturbances, IMU saturation windows, dropped IMU samples); the log-level time jump changes
// only the time stamp written to the log (FaultStage::log_time_us).

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/sensors/suite.hpp"

namespace quadnav::sensors {

enum class FaultType {
  kIrDead,          // no samples from the sensor
  kIrStuck,         // every sample reads value_m (or, if unset, the last good reading)
  kIrSpikes,        // with probability p a sample is off by +-size_m (interference, 5-4-1)
  kIrOutOfRange,    // every sample reads value_m, a value outside the sensor's usable range
  kMagThrottle,     // adds field_body * throttle (throttle = commanded U1 / max thrust)
  kMagMagnet,       // adds field_body (a magnet fixed to the frame)
  kGyroSaturation,  // the gyro clips at limit (rad/s) during the window
  kAccClipping,     // the accelerometer clips at limit (m/s^2) during the window
  kImuDrop,         // each IMU sample (gyro and accelerometer) dropped with probability p
  kTimeJump,        // log time stamps offset by jump_s during the window (a clock glitch)
};

/// Config names of the fault types (YAML `type:`), in FaultType order.
inline constexpr std::string_view kFaultTypeNames[] = {
    "ir_dead", "ir_stuck", "ir_spikes", "ir_out_of_range", "mag_throttle",
    "mag_magnet", "gyro_saturation", "acc_clipping", "imu_drop", "time_jump"};
std::string_view fault_type_name(FaultType type);

/// One entry of the scenario's `faults:` list. Times count from the release (as disturbances).
struct Fault {
  FaultType type{FaultType::kIrDead};
  int ir_sensor{0};                // IR faults: 0..5 = X1, X2, Y1, Y2, Z1, Z2
  double start_s{0.0};
  double duration_s{0.0};
  std::optional<double> value_m;   // ir_stuck (default: last good reading), ir_out_of_range
  double probability{1.0};         // ir_spikes, imu_drop: per sample [0, 1]
  double size_m{1.0};              // ir_spikes: offset magnitude [m]
  // mag_*: the added field in the body frame, in units of the earth field's magnitude (the
  // sample is re-normalised afterwards when the magnetometer normalises, 5-3-3).
  Eigen::Vector3d field_body{0.0, 0.0, 0.0};
  double limit{0.0};               // gyro_saturation [rad/s], acc_clipping [m/s^2]
  double jump_s{0.0};              // time_jump: offset of the time stamps [s]
  bool active(double t_s) const { return t_s >= start_s && t_s < start_s + duration_s; }
};

/// The physical ranges of the IMU: every sample is clamped to them (on by default: the real
/// sensors saturate; the default flight stays far inside them, so its samples do not change).
struct SensorLimits {
  bool enabled{true};
  double gyro_limit_rad_s{math::deg_to_rad(500.0)};  // IDG-300: +-500 deg/s full scale
  double acc_limit_m_s2{3.0 * kGravity_m_s2};        // ADXL330: +-3 g (minimum full scale)
};

struct FaultConfig {
  SensorLimits limits{};
  std::vector<Fault> faults{};
};

/// Throws std::invalid_argument naming the entry and field (e.g. "faults[2].probability").
void validate(const FaultConfig& config);

/// What the stage did (summed over the run).
struct FaultCounters {
  std::uint64_t gyro_clamped{0};     // samples with an axis at the limit (limits or window)
  std::uint64_t acc_clamped{0};
  std::uint64_t ir_removed{0};       // ir_dead
  std::uint64_t ir_replaced{0};      // ir_stuck, ir_out_of_range (a value was written)
  std::uint64_t ir_spikes{0};
  std::uint64_t mag_disturbed{0};
  std::uint64_t imu_dropped{0};
  std::uint64_t time_shifted{0};     // samples whose log stamp was moved
};

/// Random stream of the fault stage: make_generator(seed, kFaultStream), apart from the suite's
/// streams so that the sensor noise is the same with and without faults.
inline constexpr std::uint64_t kFaultStream = 64;

class FaultStage {
 public:
  FaultStage(const FaultConfig& config, std::uint64_t seed);

  /// Applies the limits and the faults active at t_s (time since release) to `sample` in place.
  /// throttle: commanded U1 / maximum total thrust (used by mag_throttle); normalise_mag: the
  /// magnetometer normalises its samples (5-3-3).
  void apply(double t_s, double throttle, bool normalise_mag, SimulatedSample& sample);

  /// The time stamp to log for a sample taken at time_us (t_s since release): shifted by the
  /// active time jumps, never below zero.
  std::uint64_t log_time_us(double t_s, std::uint64_t time_us);

  /// True when the stage can change anything (limits or faults); false: apply() is a no-op.
  bool any() const { return config_.limits.enabled || !config_.faults.empty(); }
  const FaultCounters& counters() const { return counters_; }
  const FaultConfig& config() const { return config_; }

 private:
  FaultConfig config_;
  Generator gen_;
  std::array<std::optional<double>, math::kIrSensorCount> last_ir_{};
  FaultCounters counters_{};
};

}  // namespace quadnav::sensors
