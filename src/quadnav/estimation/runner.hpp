#pragma once
// One interface for running a filter over sensor samples, sample by sample: what `quadnav
// estimate` loops over (replay::run_estimate), what the in-loop estimator steps
// (sim::EstimatorSource), and what owns each filter's estimate.csv schema.
//
//   hold(sample)       before the filter starts: remember the IMU values held over the first step
//   step(sample, row)  one filter step at the sample's time; fills the estimate.csv row
//   groups()           where the state holds each quantity a reference can give (for scoring)
//
// AhrsRunner runs the attitude filter (6-3), FullRunner the 15-state filter (6-4) through the
// FullStepper with its fault handling.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/full_step.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/estimation/validity.hpp"
#include "quadnav/records/estimate_csv.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::estimation {

/// A quantity a reference (truth.csv, reference.csv) can give, scored against the state.
enum class Quantity { kPosition, kVelocityBody, kAccBias, kEuler, kGyroBias };
/// Three states from `first` hold `quantity` (Euler angles are wrapped when scored).
struct StateGroup {
  Quantity quantity;
  int first;
};

/// One measurement kind's record over a run, for summary.json.
struct KindReport {
  std::string name;
  MeasurementStats stats;
  std::uint64_t downweighted{0};       // AHRS real-data options: R inflated
  std::uint64_t rejected_by_check{0};  // AHRS: not used by the motion / disturbance checks
};

class FilterRunner {
 public:
  virtual ~FilterRunner() = default;
  FilterRunner() = default;
  FilterRunner(const FilterRunner&) = delete;
  FilterRunner& operator=(const FilterRunner&) = delete;

  /// estimate.csv's columns for this filter: its states, then its measurement kinds.
  virtual const records::EstimateSchema& schema() const = 0;
  virtual const std::vector<StateGroup>& groups() const = 0;
  /// Before the filter is initialised: remember the sample's IMU values and its time.
  virtual void hold(const records::SensorSample& sample) = 0;
  /// One step at the sample. False when the sample is older than the filter (not used, counted);
  /// otherwise `row` holds the step's estimate, sigma, NIS, innovations and their variances.
  virtual bool step(const records::SensorSample& sample, records::EstimateRow& row) = 0;
  virtual Eigen::VectorXd state() const = 0;
  virtual Eigen::MatrixXd covariance() const = 0;
  /// The attitude q_ned_body and the covariance of its earth-frame error dtheta, R_true = Exp(dtheta) R
  /// (defined at every attitude, unlike the Euler block of covariance(); the attitude NEES).
  virtual Eigen::Quaterniond attitude() const = 0;
  virtual Eigen::Matrix3d attitude_error_covariance() const = 0;
  /// Per measurement kind, in the schema's kind order.
  virtual std::vector<KindReport> kinds() const = 0;
  /// Fault counts (IMU guard, IR plausibility, samples back in time, supervisor resets).
  virtual FaultSummary faults() const = 0;
  /// Changes of validity, resets and the other events of the run so far (for the verdict).
  virtual std::vector<RunEvent> events() const = 0;
  /// The validity of the last step's estimate.
  virtual Validity validity() const = 0;
};

/// The AHRS (6-3) over samples: gyro held over each prediction per `hold`, then the accelerometer,
/// the magnetometer (with its fusion timeout, MagFusionTimeout) and (if tuning().rest) the
/// zero-rate measurement at rest.
class AhrsRunner final : public FilterRunner {
 public:
  /// `filter` must be initialised before the first step() and outlive the runner.
  /// mag_fusion_timeout_s: FaultHandlingConfig::mag_fusion_timeout_s (infinite: never).
  AhrsRunner(AhrsFilter& filter, GyroHold hold, const ValidityConfig& validity = {},
             double mag_fusion_timeout_s = std::numeric_limits<double>::infinity());
  const records::EstimateSchema& schema() const override { return schema_; }
  const std::vector<StateGroup>& groups() const override { return groups_; }
  void hold(const records::SensorSample& sample) override;
  bool step(const records::SensorSample& sample, records::EstimateRow& row) override;
  Eigen::VectorXd state() const override { return filter_.state(); }
  Eigen::MatrixXd covariance() const override { return filter_.covariance(); }
  Eigen::Quaterniond attitude() const override { return filter_.attitude(); }
  Eigen::Matrix3d attitude_error_covariance() const override { return filter_.attitude_error_covariance(); }
  std::vector<KindReport> kinds() const override;
  FaultSummary faults() const override;
  std::vector<RunEvent> events() const override;
  Validity validity() const override { return validity_.last(); }
  const AhrsFilter& filter() const { return filter_; }

 private:
  AhrsFilter& filter_;
  GyroHold hold_;
  bool rest_;
  records::EstimateSchema schema_;
  std::vector<StateGroup> groups_;
  std::optional<Eigen::Vector3d> last_gyro_;
  std::uint64_t time_backwards_{0};
  ValidityMonitor validity_;
  MagFusionTimeout mag_timeout_;
  std::vector<RunEvent> reset_events_;  // the magnetometer's fusion-timeout resets
};

/// The full filter (6-4) over samples through the FullStepper (IMU guard, IR plausibility range,
/// divergence supervisor).
class FullRunner final : public FilterRunner {
 public:
  /// `filter` must be initialised before the first step() and outlive the runner.
  FullRunner(FullFilter& filter, const FaultHandlingConfig& faults, IrMask ir, GyroHold hold = GyroHold::kPrevious);
  const records::EstimateSchema& schema() const override;
  const std::vector<StateGroup>& groups() const override;
  void hold(const records::SensorSample& sample) override { stepper_.hold(sample); }
  bool step(const records::SensorSample& sample, records::EstimateRow& row) override;
  Eigen::VectorXd state() const override { return filter_.state(); }
  Eigen::MatrixXd covariance() const override { return filter_.covariance(); }
  Eigen::Quaterniond attitude() const override { return filter_.attitude(); }
  Eigen::Matrix3d attitude_error_covariance() const override {
    return filter_.error_covariance().block<3, 3>(kNavPhi, kNavPhi);
  }
  std::vector<KindReport> kinds() const override;
  FaultSummary faults() const override { return stepper_.faults(); }
  std::vector<RunEvent> events() const override { return stepper_.events(); }
  Validity validity() const override { return last_validity_; }
  const FullFilter& filter() const { return filter_; }
  const FullStepper& stepper() const { return stepper_; }
  /// The last step's supervisor reset, if it made one.
  const std::optional<ResetEvent>& last_reset() const { return last_reset_; }

 private:
  FullFilter& filter_;
  FullStepper stepper_;
  std::optional<ResetEvent> last_reset_;
  Validity last_validity_{};
};

/// The full filter's estimate.csv schema (states x_m ... gyro_bias_z_rad_s; kinds mag, ir_x1 ... ir_z2).
const records::EstimateSchema& full_filter_schema();

}  // namespace quadnav::estimation
