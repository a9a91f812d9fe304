// The flight computer navigating on its own (issue 16 items 3 and 4): the default tour flown by
// the onboard navigation filter and position control (onboard/navigator.hpp) in the simulator in
// the loop, from the simulated sensors through the ADC model (hil::OnboardFlight).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "numerics.hpp"
#include "quadnav/hil/onboard_flight.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::hil {
namespace {

using Vector15 = Eigen::Matrix<double, 15, 1>;
using Matrix15 = Eigen::Matrix<double, 15, 15>;

struct TourResult {
  double tracking_rms_m{0.0};   // truth against the trajectory, 1 kHz grid, after the hold
  double tracking_max_m{0.0};
  double estimate_rmse_m{0.0};  // navigation filter against the truth, every step
  double attitude_rmse_rad{0.0};
  double min_wall_distance_m{1e9};  // of the truth, over the flight
  std::vector<double> nees;         // 15 states, every step
  std::uint64_t steps{0};
  std::uint16_t overruns{0};
  double block[5]{0, 0, 0, 0, 0};    // NEES of each 3-state block, summed over the steps
};

// The 15-state error of the estimate against the truth, in NavIndex order (nav_filter.hpp).
Vector15 nav_error(const OnboardNavRecord& r) {
  const onboard::NavNominal& x = r.estimate.x;
  Vector15 e;
  const Eigen::Vector3d v_true = r.truth.q_ned_body.normalized() * r.truth.velocity_body_m_s;  // (3-4)
  const Eigen::Quaterniond q_est(x.q[0], x.q[1], x.q[2], x.q[3]);
  const Eigen::AngleAxisd d(r.truth.q_ned_body.normalized() * q_est.normalized().conjugate());  // R_true = Exp(dtheta) R
  for (int k = 0; k < 3; ++k) {
    e(onboard::kNavDp + k) = r.truth.position_ned_m(k) - static_cast<double>(x.p[k]);
    e(onboard::kNavDv + k) = v_true(k) - static_cast<double>(x.v[k]);
    e(onboard::kNavDba + k) = r.true_acc_bias_m_s2(k) - static_cast<double>(x.ba[k]);
    e(onboard::kNavDtheta + k) = d.angle() * d.axis()(k);
    e(onboard::kNavDbg + k) = r.true_gyro_bias_rad_s(k) - static_cast<double>(x.bg[k]);
  }
  return e;
}

Matrix15 nav_covariance(const onboard::NavState& s) {
  Matrix15 P;
  for (std::uint8_t i = 0; i < onboard::kNavStates; ++i) {
    for (std::uint8_t j = 0; j < onboard::kNavStates; ++j) P(i, j) = static_cast<double>(s.P[onboard::nav_pidx(i, j)]);
  }
  return P;
}

TourResult fly_tour(std::uint64_t seed, const std::function<void(OnboardFlightConfig&)>& edit = {}) {
  sim::Scenario scenario = sim::default_scenario();
  scenario.seed = seed;
  OnboardFlightConfig config = onboard_flight_config(scenario);
  if (edit) edit(config);
  OnboardFlight flight(config);
  const control::Trajectory tour(config.navigation.waypoints, config.navigation.trajectory_mode);
  TourResult out;
  double sum_track = 0.0;
  std::uint64_t n_track = 0;
  double sum_est = 0.0;
  double sum_att = 0.0;
  const math::Room& room = config.room;
  OnboardObservers obs;
  obs.physics = [&](std::uint64_t t_us, const vehicle::VehicleState& x) {
    if (t_us < config.release_us || t_us % 10'000 != 0) return;  // 100 Hz, as the host's tracking figure
    const double e = (x.position_ned_m - tour.sample(math::to_seconds(t_us)).position_ned_m).norm();
    sum_track += e * e;
    ++n_track;
    out.tracking_max_m = std::max(out.tracking_max_m, e);
    const Eigen::Vector3d& p = x.position_ned_m;
    const double wall = std::min({p.x(), room.x_room_m - p.x(), p.y(), room.y_room_m - p.y(), -p.z(),
                                  room.z_room_m + p.z()});
    out.min_wall_distance_m = std::min(out.min_wall_distance_m, wall);
  };
  obs.nav = [&](const OnboardNavRecord& r) {
    const Vector15 e = nav_error(r);
    sum_est += e.segment<3>(onboard::kNavDp).squaredNorm();
    sum_att += e.segment<3>(onboard::kNavDtheta).squaredNorm();
    const Matrix15 P = nav_covariance(r.estimate);
    out.nees.push_back(math::normalised_squared_error(e, P));
    for (int b = 0; b < 5; ++b) {
      const Eigen::Matrix3d Pb = P.block<3, 3>(3 * b, 3 * b);
      out.block[b] += e.segment<3>(3 * b).dot(Pb.inverse() * e.segment<3>(3 * b));
    }
    ++out.steps;
  };
  flight.run(obs);
  out.tracking_rms_m = std::sqrt(sum_track / static_cast<double>(n_track));
  out.estimate_rmse_m = std::sqrt(sum_est / static_cast<double>(out.steps));
  out.attitude_rmse_rad = std::sqrt(sum_att / static_cast<double>(out.steps));
  out.overruns = flight.navigator()->overruns;
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Item 4's target: the default tour on 20 seeds, each tracked to 0.15 m RMS or better, inside the
// room throughout, every navigation step done within its period, and the estimate's NEES (15
// states, against the truth) inside the 99 % band of a 20-run average at nearly every step.
TEST(OnboardNavigation, DefaultTourOnTwentySeedsTracksWithinFifteenCentimetresWithAConsistentEstimate) {
  constexpr int kRuns = 20;
  std::vector<TourResult> runs;
  for (std::uint64_t seed = 1; seed <= kRuns; ++seed) runs.push_back(fly_tour(seed));
  double worst_rms = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const TourResult& r = runs[i];
    SCOPED_TRACE("seed " + std::to_string(i + 1));
    EXPECT_LE(r.tracking_rms_m, 0.15);
    EXPECT_LE(r.tracking_max_m, 0.35);
    EXPECT_GT(r.min_wall_distance_m, 0.1);  // the lowest point is the start, 0.3 m over the floor
    EXPECT_LE(r.estimate_rmse_m, 0.05);
    EXPECT_EQ(r.overruns, 0);
    EXPECT_EQ(r.nees.size(), runs.front().nees.size());
    worst_rms = std::max(worst_rms, r.tracking_rms_m);
  }
  const math::Interval band = math::chi2_average_interval(0.99, 15, kRuns);
  const std::size_t steps = runs.front().nees.size();
  std::size_t inside = 0;
  std::vector<double> all;
  for (std::size_t k = 0; k < steps; ++k) {
    double s = 0.0;
    for (const TourResult& r : runs) s += r.nees[k];
    const double avg = s / kRuns;
    all.push_back(avg);
    if (avg >= band.lower && avg <= band.upper) ++inside;
  }
  const double fraction = static_cast<double>(inside) / static_cast<double>(steps);
  double block[5] = {0, 0, 0, 0, 0};  // the mean NEES of each 3-state block (3 if consistent)
  for (const TourResult& r : runs) {
    for (int i = 0; i < 5; ++i) block[i] += r.block[i] / static_cast<double>(steps * kRuns);
  }
  double est = 0.0;
  for (const TourResult& r : runs) est += r.estimate_rmse_m / kRuns;
  std::printf("per block (p, v, lambda_A, theta, lambda_g): %.2f %.2f %.2f %.2f %.2f; estimate position RMSE, "
              "mean over the runs: %.4f m\n",
              block[0], block[1], block[2], block[3], block[4], est);
  std::printf("20 seeds: worst tracking RMS %.4f m; NEES (15) averaged over the runs: mean %.2f, "
              "%.1f %% of %zu steps inside [%.2f, %.2f]\n",
              worst_rms, mean(all), 100.0 * fraction, steps, band.lower, band.upper);
  EXPECT_GE(fraction, 0.90);
  EXPECT_GT(mean(all), band.lower);
  EXPECT_LT(mean(all), band.upper);
}

}  // namespace
}  // namespace quadnav::hil
