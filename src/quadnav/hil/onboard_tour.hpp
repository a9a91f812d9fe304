#pragma once
// A scenario's tour flown by the flight computer on its own navigation task (issue 16 item 4;
// `quadnav simulate --fly-on onboard`): hil::OnboardFlight with navigation.enabled, scored and
// written as a run directory (docs/onboard.md, "Flown in the loop").
//
// Files: truth.csv (100 Hz, without the bias columns), estimate.csv (one row a navigation step: the onboard filter's
// state in the Euler view of (6-29) with its sigmas, estimation::euler_view_of_error_state),
// meta.yaml and summary.json. No sensors.csv: the onboard code reads ADC counts, not SI samples.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/hil/onboard_flight.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::hil {

using NavErrorVector = Eigen::Matrix<double, 15, 1>;
using NavErrorMatrix = Eigen::Matrix<double, 15, 15>;

/// The onboard filter's 15-state error against the truth, in NavIndex order (nav_filter.hpp):
/// true minus estimated, R_true = Exp(dtheta) R.
NavErrorVector nav_error(const OnboardNavRecord& record);
/// Its covariance P (the stored upper triangle) as a full matrix.
NavErrorMatrix nav_covariance(const onboard::NavState& state);

/// Scores of one tour: tracking on the 100-Hz grid after the power-on hold, the estimate at every
/// navigation step.
class TourScorer {
 public:
  explicit TourScorer(const OnboardFlightConfig& config);
  void on_physics(std::uint64_t time_us, const vehicle::VehicleState& truth);
  void on_nav(const OnboardNavRecord& record);
  /// The same with P = nav_covariance(record.estimate), for a caller that has it already.
  void on_nav(const OnboardNavRecord& record, const NavErrorMatrix& P);

  double tracking_rms_m() const;
  double tracking_max_m() const { return tracking_max_m_; }
  double final_error_m() const { return final_error_m_; }
  /// Smallest distance of the true position to any wall, floor or ceiling.
  double min_wall_distance_m() const { return min_wall_m_; }
  double position_rmse_m() const;
  double attitude_rmse_rad() const;  // the error's whole angle
  double mean_nees() const;
  /// Per step: the NEES (15 states) and the NEES of each 3-state block (p, v, lambda_A, theta, lambda_g).
  const std::vector<double>& nees() const { return nees_; }
  const std::array<double, 5>& block_nees_sum() const { return block_sum_; }
  std::size_t steps() const { return nees_.size(); }

 private:
  control::Trajectory tour_;
  math::Room room_;
  std::uint64_t release_us_;
  double track_sq_{0.0};
  std::uint64_t track_n_{0};
  double tracking_max_m_{0.0};
  double final_error_m_{0.0};
  double min_wall_m_{1e300};
  double pos_sq_{0.0};
  double att_sq_{0.0};
  std::vector<double> nees_;
  std::array<double, 5> block_sum_{};
};

struct OnboardTourSummary {
  double duration_s{0.0};
  double tracking_rms_m{0.0};
  double tracking_max_m{0.0};
  double final_error_m{0.0};
  double min_wall_distance_m{0.0};
  double nav_rate_hz{0.0};
  std::size_t steps{0};
  double position_rmse_m{0.0};
  double attitude_rmse_rad{0.0};
  double mean_nees{0.0};
  std::uint16_t overruns{0};
  std::uint64_t truth_rows{0};
  double wall_time_s{0.0};
};

/// Flies the scenario on the flight computer and writes out_dir's files (atomically, committed at
/// the end). config: onboard_flight_config(scenario), as the caller built (and validated) it.
OnboardTourSummary fly_onboard(const sim::Scenario& scenario, const OnboardFlightConfig& config,
                               const std::string& out_dir);

}  // namespace quadnav::hil
