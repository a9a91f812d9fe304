#pragma once
// One step of the full navigation filter at a sensor sample, with its fault handling: the one
// loop body shared by `quadnav estimate` (replay::run_estimate, through FullRunner) and the in-loop estimator
// (sim::EstimatorSource), so a log and a live flight are filtered alike.
//
//   step(sample):  a sample older than the filter: not used (counted)
//                  an IMU gap beyond dead_reckoning_gap_s: dead reckoning ends (no prediction
//                  across it, every group invalid) until the filter is re-initialised from the
//                  measurements of the supervisor's reinit window after the gap
//                  predict_guarded to the sample's time with the last IMU sample held (6-10), or
//                  with this sample's own (GyroHold::kCurrent)
//                  update the magnetometer (its fusion timeout: a heading the gate rejected
//                  for longer than mag_fusion_timeout_s is reset to this reading's), then each
//                  IR range in the mask that passes the plausibility range
//                  (FaultHandlingConfig::ir_min_m/ir_max_m)
//                  the fusion timeout: an axis whose ranges the gates rejected for longer than
//                  fusion_timeout_s is reset to this sample's ranges
//                  the divergence supervisor: NIS windows, recent samples, reset if diverged
//                  the validity of position, velocity and attitude (validity.hpp)
//                  remember this sample's IMU values for the next prediction

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/estimation/validity.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::estimation {

/// What one step did: per FullMeasurementKind the update's result (empty where that kind did
/// not update), the IR readings refused as outside the plausibility range, and the supervisor's
/// reset if it made one.
struct FullStepResult {
  bool used{false};  // false: the sample was older than the filter and skipped
  std::array<std::optional<UpdateResult>, kFullKinds> updates{};
  std::array<bool, math::kIrSensorCount> ir_out_of_range{};  // counted in faults' ir_out_of_range
  std::optional<ResetEvent> reset;
  Validity validity{};
};

/// Which IMU sample drives the prediction from row k-1 to row k: the previous row's (held, (6-10) as
/// the thesis's loop) or row k's own (a sensor whose sample at t_k is the rate and the specific force
/// over the interval ending at t_k, e.g. BROAD). The AHRS holds the gyro sample, the full filter the
/// gyro and accelerometer sample (they are one IMU sample). Config key `gyro_hold`.
enum class GyroHold { kPrevious, kCurrent };

class FullStepper {
 public:
  /// `filter` must outlive the stepper; it is initialised by the caller before the first step().
  FullStepper(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir,
              GyroHold hold = GyroHold::kPrevious);

  /// Before the filter is initialised: only remember the sample's IMU values (held over the
  /// first prediction) and its time.
  void hold(const records::SensorSample& sample);
  FullStepResult step(const records::SensorSample& sample);

  /// The fault counts so far (IMU guard counters from the filter, out-of-range IR readings,
  /// samples back in time, the supervisor's resets).
  [[nodiscard]] FaultSummary faults() const;
  /// Every change of validity and every reset so far, in time order of their steps.
  [[nodiscard]] const std::vector<RunEvent>& events() const { return events_; }
  [[nodiscard]] const ValidityMonitor& validity() const { return validity_; }
  /// The latest gyro and accelerometer samples (held over the next prediction), if any.
  [[nodiscard]] const std::optional<Eigen::Vector3d>& last_gyro() const { return last_gyro_; }
  [[nodiscard]] const std::optional<Eigen::Vector3d>& last_acc() const { return last_acc_; }

 private:
  void remember_imu(const records::SensorSample& sample);
  void fusion_timeout(const records::SensorSample& sample, const FullStepResult& out);
  GroupView view() const;
  Validity update_validity(std::uint64_t time_us);

  static constexpr std::uint64_t kNever = ~std::uint64_t{0};

  FullFilter& filter_;
  FaultHandlingConfig config_;
  GyroHold hold_;
  IrMask ir_;
  DivergenceSupervisor supervisor_;
  std::optional<Eigen::Vector3d> last_gyro_, last_acc_;
  std::uint64_t last_imu_us_{0};
  std::uint64_t ir_out_of_range_{0};
  std::uint64_t time_backwards_{0};
  ValidityMonitor validity_;
  std::uint64_t seen_initialisations_{0};
  // The end of dead reckoning: re-initialise once the reinit window after the gap has passed.
  std::optional<std::uint64_t> reinit_at_us_;
  std::uint64_t dead_reckoning_ends_{0};
  // Per axis (x, y, z): since when its ranges have only been rejected (kNever: one was accepted).
  std::array<std::uint64_t, 3> rejected_since_us_{kNever, kNever, kNever};
  std::uint64_t fusion_timeout_resets_{0};
  MagFusionTimeout mag_timeout_;
  std::size_t skipped_seen_{0};
  std::size_t validity_events_seen_{0};
  std::vector<RunEvent> events_;
};

}  // namespace quadnav::estimation
