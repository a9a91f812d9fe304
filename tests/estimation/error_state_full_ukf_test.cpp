// The error-state full filter on the unscented engine (`full: {formulation: mekf, engine: ukf}`):
// the 31 sigma points of the 15-state error around the nominal, propagated through
// NavMekfModel::derivative, the error mean moved into the nominal after every step. On the
// tumbling flights of tumbling_flight.hpp (shared with error_state_full_test.cpp): Monte Carlo NEES
// through the Euler singularity, agreement with the error-state EKF on a gentle flight of the
// same data, flips through 180 deg of tilt, the same output for the same seed; and the mean shift
// of the prediction that only the unscented engine sees.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"
#include "tumbling_flight.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kG = 9.806;
using test::grand_mean;
using test::run_tumbling;
using test::TumblingOptions;
using test::TumblingResult;
using test::tumbling_tuning;

// The error-state EKF's Monte Carlo test (test::expect_tumbling_consistent) on the unscented
// engine, 20 runs x 20 s (a UKF step costs several EKF steps).
TEST(FullFilter, ErrorStateUnscentedMonteCarloNeesIsConsistentThroughTheEulerSingularity) {
  const test::TumblingMonteCarlo mc =
      test::tumbling_monte_carlo(tumbling_tuning(FilterEngine::kUkf), 61, 20, 20.0, 20);
  test::expect_tumbling_consistent(mc);
  // Ambiguous IR samples (the sigma points' rays on different walls, skipped) are the corners' few.
  const double ambiguous_share =
      static_cast<double>(mc.ir_ambiguous) / static_cast<double>(mc.ir_accepted + mc.ir_ambiguous);
  EXPECT_LT(ambiguous_share, 0.03);
  std::printf("[ figures  ] error-state UKF: grand ANEES %.2f (15 dof), %d of %zu runs past |theta| 85 deg, max "
              "|theta| %.2f deg, %d of %zu checks inside [%.2f, %.2f], worst final error %.3f m, %.2f deg, IR "
              "ambiguous %.2f %%\n",
              mc.grand, mc.singular_runs, mc.nees.size(), math::rad_to_deg(mc.max_theta_rad), mc.inside,
              mc.nees.front().size(), mc.bounds.lower, mc.bounds.upper, mc.worst_final_position_m,
              math::rad_to_deg(mc.worst_final_attitude_rad), 100.0 * ambiguous_share);
}

// On a gentle flight (rates up to 0.15 rad/s from a level start) the first-order filter is nearly
// exact, so the two engines, fed the same samples (equal seeds), agree to a small part of their
// sigma once the start's P0 has been worked off (in the first second, where P0's 3-deg attitude
// sigma meets the first measurements, by up to 0.53 sigma), their sigmas agree to a few per cent
// throughout, and both end on the truth.
TEST(FullFilter, ErrorStateUnscentedAgreesWithTheErrorStateEkfOnAGentleFlight) {
  TumblingOptions gentle;
  gentle.rate_scale = 0.1;
  gentle.initial_euler_rad = Eigen::Vector3d(0.05, -0.03, 2.0);
  constexpr int kCheckEvery = 20;  // 0.1 s
  double worst_start = 0.0, worst_after = 0.0, worst_sigma = 0.0, worst_position = 0.0, worst_attitude = 0.0;
  for (std::uint64_t seed = 71; seed < 76; ++seed) {
    std::mt19937_64 a(seed), b(seed);
    const TumblingResult ekf = run_tumbling(tumbling_tuning(FilterEngine::kEkf), a, 10.0, kCheckEvery, gentle);
    const TumblingResult ukf = run_tumbling(tumbling_tuning(FilterEngine::kUkf), b, 10.0, kCheckEvery, gentle);
    ASSERT_EQ(ekf.errors.size(), ukf.errors.size());
    for (std::size_t c = 0; c < ekf.errors.size(); ++c) {
      // The estimates' difference is the errors' (the truth is the same), per state in the EKF's sigma.
      const NavModel::StateVector sigma = ekf.P[c].diagonal().cwiseSqrt();
      const double d = (ukf.errors[c] - ekf.errors[c]).cwiseQuotient(sigma).cwiseAbs().maxCoeff();
      (c < 10 ? worst_start : worst_after) = std::max(c < 10 ? worst_start : worst_after, d);
      const NavModel::StateVector sigma_ukf = ukf.P[c].diagonal().cwiseSqrt();
      worst_sigma = std::max(worst_sigma, (sigma_ukf.cwiseQuotient(sigma).array() - 1.0).abs().maxCoeff());
    }
    worst_position = std::max({worst_position, ekf.final_position_error_m, ukf.final_position_error_m});
    worst_attitude = std::max({worst_attitude, ekf.final_attitude_error_rad, ukf.final_attitude_error_rad});
  }
  EXPECT_LT(worst_start, 0.7);
  EXPECT_LT(worst_after, 0.15);
  EXPECT_LT(worst_sigma, 0.05);
  EXPECT_LT(worst_position, 0.05);
  EXPECT_LT(worst_attitude, math::deg_to_rad(0.5));
  std::printf("[ figures  ] gentle flight, UKF vs EKF error state: largest difference %.3f sigma in the first "
              "second, %.3f sigma after it; sigmas within %.1f %%; worst final error %.3f m, %.2f deg\n",
              worst_start, worst_after, 100.0 * worst_sigma, worst_position, math::rad_to_deg(worst_attitude));
}

// The reason for the formulation: a vehicle that flips about its pitch axis (1.2 rad/s, 10 s:
// upside down twice, through theta = +-90 deg four times) while it moves about the room. After
// the first second the attitude error stays under a degree at every step, and the NEES over 10
// runs is consistent. The control: the Euler state (6-29) on the same engine and the same samples
// is overconfident through the flips and loses the attitude (here by up to 179 deg) where E(phi, theta)
// (3-2) is singular.
TEST(FullFilter, ErrorStateUnscentedFlipsThroughAHundredAndEightyDegreesOfTilt) {
  TumblingOptions flip;
  flip.constant_rate_rad_s = Eigen::Vector3d(0.0, 1.2, 0.0);
  flip.initial_euler_rad = Eigen::Vector3d(0.0, 0.0, 0.5);
  FullTuning euler = tumbling_tuning(FilterEngine::kUkf);
  euler.formulation = FullFormulation::kEuler;
  constexpr int kRuns = 10;
  std::vector<std::vector<double>> runs, euler_runs;
  double min_tilt = 1e9, worst_attitude = 0.0, worst_position = 0.0, euler_worst_attitude = 0.0;
  for (int r = 0; r < kRuns; ++r) {
    std::mt19937_64 rng(81 + static_cast<std::uint64_t>(r)), same(81 + static_cast<std::uint64_t>(r));
    const TumblingResult res = run_tumbling(tumbling_tuning(FilterEngine::kUkf), rng, 10.0, 20, flip);
    runs.push_back(res.nees);
    min_tilt = std::min(min_tilt, res.max_tilt_rad);
    worst_attitude = std::max(worst_attitude, res.max_attitude_error_rad);
    worst_position = std::max(worst_position, res.final_position_error_m);
    const TumblingResult control = run_tumbling(euler, same, 10.0, 20, flip);
    euler_runs.push_back(control.nees);
    euler_worst_attitude = std::max(euler_worst_attitude, control.max_attitude_error_rad);
  }
  EXPECT_GT(min_tilt, math::deg_to_rad(179.0));  // every run was upside down
  EXPECT_LT(worst_attitude, math::deg_to_rad(1.0));
  EXPECT_LT(worst_position, 0.1);
  // The checks of one run are correlated: the grand mean against the 10-run interval, not the
  // one of every sample.
  const math::Interval bounds = math::chi2_average_interval(0.95, 15, kRuns);
  const double grand = grand_mean(runs);
  const double euler_grand = grand_mean(euler_runs);
  EXPECT_TRUE(bounds.contains(grand)) << grand << " outside [" << bounds.lower << ", " << bounds.upper << "]";
  EXPECT_GT(euler_grand, bounds.upper);
  EXPECT_GT(euler_worst_attitude, 3.0 * worst_attitude);
  std::printf("[ figures  ] flips through 180 deg (10 runs): error-state UKF grand ANEES %.2f (10-run interval "
              "[%.2f, %.2f]), worst attitude error after 1 s %.2f deg, worst final position error %.3f m; Euler "
              "state on the UKF: ANEES %.2f, worst attitude error %.2f deg\n",
              grand, bounds.lower, bounds.upper, math::rad_to_deg(worst_attitude), worst_position, euler_grand,
              math::rad_to_deg(euler_worst_attitude));
}

TEST(FullFilter, ErrorStateUnscentedRunIsTheSameBitForBitForTheSameSeed) {
  std::mt19937_64 a(5), b(5);
  const std::vector<double> first = run_tumbling(tumbling_tuning(FilterEngine::kUkf), a, 3.0, 50).nees;
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, run_tumbling(tumbling_tuning(FilterEngine::kUkf), b, 3.0, 50).nees);
}

// One prediction from an uncertain attitude: the sigma points' mean of Exp(dtheta) a is a +
// (P_theta - tr(P_theta) I) a / 2 to second order (E[[dtheta x]^2] = P_theta - tr(P_theta) I), a
// shorter specific force than the EKF's a = R f. The unscented filter moves that mean into the
// nominal velocity and leaves a zero error; the EKF's error is zero by f(0) = 0.
TEST(FullFilter, ErrorStateUnscentedPredictionMovesTheSecondOrderMeanIntoTheNominal) {
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 2.0, 2.0, -2.0;
  x.segment<3>(kNavPhi) << 0.2, -0.1, 0.7;
  NavModel::StateMatrix P = NavModel::StateMatrix::Identity() * 1e-4;
  P.block<3, 3>(kNavPhi, kNavPhi) = Eigen::Vector3d(0.1, 0.05, 0.08).cwiseAbs2().asDiagonal();
  FullFilter ekf(FullSetup{}, tumbling_tuning(FilterEngine::kEkf));
  FullFilter ukf(FullSetup{}, tumbling_tuning(FilterEngine::kUkf));
  ekf.initialise(0, x, P);
  ukf.initialise(0, x, P);
  const Eigen::Matrix3d P_theta = ukf.error_covariance().block<3, 3>(kNavPhi, kNavPhi);
  const Eigen::Matrix3d R = ukf.attitude().toRotationMatrix();
  const Eigen::Vector3d acc(0.5, -0.3, -kG);  // gyro 0: R_mid = R
  const double dt = 0.01;
  ekf.predict(10000, Eigen::Vector3d::Zero(), acc);
  ukf.predict(10000, Eigen::Vector3d::Zero(), acc);
  EXPECT_EQ(ekf.error_state_core().state(), NavMekfModel::StateVector::Zero());
  EXPECT_EQ(ukf.error_state_core().state(), NavMekfModel::StateVector::Zero());
  const Eigen::Vector3d a = R * acc;
  const Eigen::Vector3d expected = 0.5 * dt * (P_theta - P_theta.trace() * Eigen::Matrix3d::Identity()) * a;
  const Eigen::Vector3d shift = ukf.velocity_ned() - ekf.velocity_ned();
  // Fourth-order terms of the sigma points (spread sqrt(15) sigma) are a few per cent of it.
  EXPECT_LT((shift - expected).norm(), 0.05 * expected.norm()) << shift.transpose() << " vs " << expected.transpose();
  EXPECT_GT(expected.norm(), 1e-4);
  EXPECT_LT((ukf.attitude().coeffs() - ekf.attitude().coeffs()).norm(), 1e-12);  // dtheta_dot has no mean
}

// The combination is accepted and runs the error-state unscented engine; the Euler engines and the
// error-state EKF are not there to be asked for; the small-angle rays stay refused; the
// heading-only magnetometer (constrained_update.hpp, a linear update on either engine's P) never
// tilts the unscented filter either.
TEST(FullFilter, ErrorStateRunsOnTheUnscentedEngine) {
  const FullFilter f(FullSetup{}, tumbling_tuning(FilterEngine::kUkf));
  EXPECT_EQ(f.formulation(), FullFormulation::kMekf);
  EXPECT_NO_THROW(static_cast<void>(f.error_state_unscented_engine()));
  EXPECT_THROW(static_cast<void>(f.error_state_engine()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.unscented_engine()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.engine()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.core()), std::logic_error);
  FullTuning small = tumbling_tuning(FilterEngine::kUkf);
  small.ir_form = IrModelForm::kSmallAngle;
  EXPECT_THROW(FullFilter(FullSetup{}, small), std::invalid_argument);

  FullSetup setup;
  setup.mag_inclination_rad = math::deg_to_rad(60.0);
  FullTuning heading = tumbling_tuning(FilterEngine::kUkf);
  heading.mag_heading_only = true;
  heading.mag_heading_var_rad2 = 1e-3;
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 2.0, 2.0, -2.0;
  x.segment<3>(kNavPhi) << 0.1, -0.2, 0.3;
  FullFilter h(setup, heading);
  h.initialise(0, x, NavModel::StateMatrix::Identity() * 1e-2);
  const Eigen::Vector3d m_off = math::magnetic_reference_ned(setup.room, math::deg_to_rad(70.0), math::deg_to_rad(5.0));
  const Eigen::Quaterniond q0 = h.attitude();
  ASSERT_EQ(h.update_mag(q0.toRotationMatrix().transpose() * m_off).status, UpdateStatus::kAccepted);
  const Eigen::Vector3d turn = vector_from_quaternion(h.attitude() * q0.conjugate());
  EXPECT_LT(turn.head<2>().norm(), 1e-12);
  EXPECT_GT(std::abs(turn.z()), 1e-3);
  EXPECT_EQ(h.stats(kFullMag).accepted, 1u);
}

}  // namespace
}  // namespace quadnav::estimation
