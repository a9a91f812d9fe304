#pragma once
// The full navigation filter in the loop (`fly_on: estimate`, issue 3 item 6): a StateSource that
// runs estimation::FullFilter on the simulated sensor samples as they arrive and hands the
// controller its estimate. It never reads the truth the Simulator passes to observe() (nor the
// true biases and walls inside the samples): only the sensor values and the known setup (room,
// field, mounting points) taken from the scenario.
//
//   hold [0, init_window): the vehicle sits still; acc, mag and the IR ranges are averaged
//   release:               initialise_from_samples(averages), then per sample time the step
//                          `quadnav estimate` runs on a log (estimation::FullRunner): predict with the
//                          IMU guard (last IMU sample held) -> mag -> the chosen IR ranges inside
//                          the plausibility range -> divergence supervisor (reset if enabled)
//   controller tick:       NavState from the estimate, rates = last gyro - estimated gyro bias

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {

/// The in-loop filter failed (it threw, its state became non-finite, or its position left the
/// room): the run stops rather than fly on garbage. what() says what and when.
class EstimatorDiverged : public std::runtime_error {
 public:
  EstimatorDiverged(std::uint64_t time_us, const std::string& what);
  [[nodiscard]] std::uint64_t time_us() const { return time_us_; }

 private:
  std::uint64_t time_us_;
};

struct EstimatorSourceConfig {
  estimation::FullSetup setup{};
  estimation::FullTuning tuning{};
  estimation::IrMask ir{estimation::kAllIr};
  std::uint64_t init_window_us{1'000'000};  // the hold (StateSource::hold_us)
  // The estimate may lie this far outside the room before the run is stopped (noise near a wall);
  // with the supervisor enabled, this far beyond the supervisor's own margin (it resets first) [m].
  double room_margin_m{0.25};
  estimation::FaultHandlingConfig faults{};  // IR plausibility range, divergence supervisor
};

/// The filter's setup from what the flight software would know of this scenario: gravity, the
/// room, the magnetometer's inclination and declination, the IR mounting points; gates per
/// scenario.estimator.gate; fault handling per scenario.estimator.faults and .imu_guard (the guard's
/// nominal period is the gyro's sample period).
EstimatorSourceConfig estimator_source_config(const Scenario& scenario);

/// One filter step (a sample time after the initialisation): the estimate.csv row the runner
/// filled (estimation::full_filter_schema()), and the supervisor's reset if it made one.
struct EstimatorStep {
  std::uint64_t time_us{0};
  const records::EstimateRow* row{nullptr};
  std::optional<estimation::ResetEvent> reset;  // the supervisor re-initialised the filter at this step
};

class EstimatorSource final : public StateSource {
 public:
  /// Throws std::invalid_argument for an empty IR set or a zero window.
  explicit EstimatorSource(const EstimatorSourceConfig& config);
  EstimatorSource(const EstimatorSource&) = delete;  // the stepper refers to filter_
  EstimatorSource& operator=(const EstimatorSource&) = delete;

  void observe(std::uint64_t time_us, const vehicle::VehicleState& truth,
               const records::SensorSample& sample) override;
  /// Position, NED velocity (the body velocity rotated by the estimated attitude), Euler angles,
  /// and body rates = the latest gyro sample minus the estimated gyro bias. Throws
  /// std::logic_error before the initialisation (the Simulator does not ask then).
  control::NavState nav_state(std::uint64_t time_us) const override;
  std::uint64_t hold_us() const override { return config_.init_window_us; }

  /// Called after every filter step (for estimate.csv).
  void set_step_observer(std::function<void(const EstimatorStep&)> observer) { step_observer_ = std::move(observer); }

  [[nodiscard]] bool initialised() const { return filter_.initialised(); }
  [[nodiscard]] const estimation::FullFilter& filter() const { return filter_; }
  [[nodiscard]] const EstimatorSourceConfig& config() const { return config_; }
  /// Samples averaged for the initialisation (accelerometer).
  [[nodiscard]] int init_samples() const { return still_.acc_samples(); }
  /// IMU clipping and gaps, IR readings out of range, supervisor resets so far (summary.json).
  [[nodiscard]] estimation::FaultSummary faults() const { return runner_.faults(); }
  /// Changes of validity, resets and the other events of the in-loop filter so far.
  [[nodiscard]] std::vector<estimation::RunEvent> events() const { return runner_.events(); }

 private:
  void initialise();
  void check(std::uint64_t time_us) const;

  EstimatorSourceConfig config_;
  estimation::FullFilter filter_;
  estimation::FullRunner runner_;  // after filter_, which it steps
  records::EstimateRow row_{estimation::full_filter_schema()};
  std::function<void(const EstimatorStep&)> step_observer_;
  // Averages over the hold.
  estimation::StillWindow still_;  // the held-still start's sums
  std::uint64_t last_sample_us_{0};
};

}  // namespace quadnav::sim
