#pragma once
// One step of the full navigation filter at a sensor sample, with its fault handling: the one
// loop body shared by `quadnav estimate` (replay::run_estimate, through FullRunner) and the in-loop estimator
// (sim::EstimatorSource), so a log and a live flight are filtered alike.
//
//   step(sample):  a sample older than the filter: not used (counted)
//                  predict_guarded to the sample's time with the last IMU sample held (6-10)
//                  update the magnetometer, then each IR range in the mask that passes the
//                  plausibility range (FaultHandlingConfig::ir_min_m/ir_max_m)
//                  the divergence supervisor: NIS windows, recent samples, reset if diverged
//                  remember this sample's IMU values for the next prediction

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::estimation {

/// What one step did: per FullMeasurementKind the update's result (empty where that kind did
/// not update), and the supervisor's reset if it made one.
struct FullStepResult {
  bool used{false};  // false: the sample was older than the filter and skipped
  std::array<std::optional<UpdateResult>, kFullKinds> updates{};
  std::optional<ResetEvent> reset;
};

class FullStepper {
 public:
  /// `filter` must outlive the stepper; it is initialised by the caller before the first step().
  FullStepper(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir);

  /// Before the filter is initialised: only remember the sample's IMU values (held over the
  /// first prediction) and its time.
  void hold(const records::SensorSample& sample);
  FullStepResult step(const records::SensorSample& sample);

  /// The fault counts so far (IMU guard counters from the filter, out-of-range IR readings,
  /// samples back in time, the supervisor's resets).
  [[nodiscard]] FaultSummary faults() const;
  /// The latest gyro and accelerometer samples (held over the next prediction), if any.
  [[nodiscard]] const std::optional<Eigen::Vector3d>& last_gyro() const { return last_gyro_; }
  [[nodiscard]] const std::optional<Eigen::Vector3d>& last_acc() const { return last_acc_; }

 private:
  void remember_imu(const records::SensorSample& sample);

  FullFilter& filter_;
  FaultHandlingConfig config_;
  IrMask ir_;
  DivergenceSupervisor supervisor_;
  std::optional<Eigen::Vector3d> last_gyro_, last_acc_;
  std::uint64_t last_imu_us_{0};
  std::uint64_t ir_out_of_range_{0};
  std::uint64_t time_backwards_{0};
};

}  // namespace quadnav::estimation
