// The error-state full filter (`full.formulation: mekf`, nav_mekf_model.hpp) on the tumbling
// flights of tumbling_flight.hpp: the attitude driven by sinusoidal body rates of up to 1.5 rad/s
// from a start at theta = 0.3 rad, so that many runs come within a few degrees of theta = +-90 deg
// where the Euler state (6-29) is singular. Monte Carlo NEES of the 15-state error [dp, dv (NED),
// dlambda_A, dtheta, dlambda_g] against its covariance, a negative control with a wrong Q, and
// the same output for the same seed. The unscented engine on the same flights:
// error_state_full_ukf_test.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"
#include "tumbling_flight.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kG = 9.806;
using test::grand_mean;
using test::run_tumbling;
using test::tumbling_tuning;

// 40 runs x 20 s through theta = +-90 deg (test::expect_tumbling_consistent), one of them
// within 1 deg of it.
TEST(FullFilter, ErrorStateMonteCarloNeesIsConsistentThroughTheEulerSingularity) {
  const test::TumblingMonteCarlo mc = test::tumbling_monte_carlo(tumbling_tuning(), 51, 40, 20.0, 20);
  test::expect_tumbling_consistent(mc);
  EXPECT_GT(mc.max_theta_rad, math::deg_to_rad(89.0));
  std::printf("[ figures  ] error-state full filter: grand ANEES %.2f (15 dof), %d of %zu runs past |theta| 85 deg, "
              "max |theta| %.2f deg, %d of %zu checks inside [%.2f, %.2f], worst final error %.3f m, %.2f deg\n",
              mc.grand, mc.singular_runs, mc.nees.size(), math::rad_to_deg(mc.max_theta_rad), mc.inside,
              mc.nees.front().size(), mc.bounds.lower, mc.bounds.upper, mc.worst_final_position_m,
              math::rad_to_deg(mc.worst_final_attitude_rad));
}

// The same check has the power to fail: a filter that believes its IMU 10x better than the one
// simulated (the truth keeps the tuning's noise) is overconfident beyond the interval.
TEST(FullFilter, ErrorStateMonteCarloNeesDetectsAnUnderstatedImuNoise) {
  std::mt19937_64 rng(52);
  constexpr int kRuns = 20;
  std::vector<std::vector<double>> runs;
  for (int r = 0; r < kRuns; ++r) {
    const FullTuning truth_tuning = tumbling_tuning();
    FullTuning filter_tuning = truth_tuning;
    filter_tuning.gyro_noise_var /= 10.0;
    filter_tuning.acc_noise_var /= 10.0;
    test::TumblingOptions options;
    options.truth_psd = truth_tuning.noise_psd();
    runs.push_back(run_tumbling(filter_tuning, rng, 20.0, 20, options).nees);
  }
  const double grand = grand_mean(runs);
  EXPECT_GT(grand, math::chi2_average_interval(0.95, 15, kRuns * static_cast<int>(runs.front().size())).upper);
  std::printf("[ figures  ] error-state full filter, IMU noise understated 10x: grand ANEES %.2f\n", grand);
}

TEST(FullFilter, ErrorStateRunIsTheSameBitForBitForTheSameSeed) {
  std::mt19937_64 a(5), b(5);
  const std::vector<double> first = run_tumbling(tumbling_tuning(), a, 3.0, 50).nees;
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, run_tumbling(tumbling_tuning(), b, 3.0, 50).nees);  // every value, bit for bit
}

// The Euler view (state(), covariance(), what estimate.csv shows) of an error-state filter is the
// nominal and the error covariance mapped to first order: mapping it back gives the error
// covariance, and initialise() of the view reproduces the filter's own view.
TEST(FullFilter, ErrorStateEulerViewMapsBackToTheErrorCovariance) {
  std::mt19937_64 rng(53);
  FullFilter f(FullSetup{}, tumbling_tuning());
  NavModel::StateVector x = test::random_nav_state(rng, math::Room{});
  x.segment<3>(kNavU) << 0.3, -0.2, 0.1;
  NavModel::StateMatrix A = NavModel::StateMatrix::Random();
  const NavModel::StateMatrix P = 0.01 * A * A.transpose() + 1e-4 * NavModel::StateMatrix::Identity();
  f.initialise(0, x, P);
  EXPECT_LT((f.state() - x).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((f.covariance() - P).cwiseAbs().maxCoeff(), 1e-10);
  // The view's velocity is the body velocity of the NED nominal.
  EXPECT_LT((f.attitude().toRotationMatrix().transpose() * f.velocity_ned() - x.segment<3>(kNavU)).norm(), 1e-12);
  // Advance a second without measurements: the view moves with the nominal, the error stays zero.
  for (int k = 1; k <= 100; ++k) {
    f.predict(static_cast<std::uint64_t>(k) * 10000, Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(0.1, 0.2, -kG));
  }
  EXPECT_EQ(f.error_state_engine().state(), NavMekfModel::StateVector::Zero());
  FullFilter g(FullSetup{}, tumbling_tuning());
  g.initialise(0, f.state(), f.covariance());
  EXPECT_LT((g.error_covariance() - f.error_covariance()).cwiseAbs().maxCoeff(),
            1e-9 * f.error_covariance().cwiseAbs().maxCoeff());
}

TEST(FullFilter, ErrorStateNeedsTheExactRays) {
  FullTuning t = tumbling_tuning();
  t.ir_form = IrModelForm::kSmallAngle;
  EXPECT_THROW(FullFilter(FullSetup{}, t), std::invalid_argument);
  FullTuning euler;
  euler.mag_heading_only = true;  // an option of the error state only
  EXPECT_THROW(FullFilter(FullSetup{}, euler), std::invalid_argument);
  const FullFilter f(FullSetup{}, tumbling_tuning());
  EXPECT_THROW(static_cast<void>(f.engine()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.core()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.error_state_unscented_engine()), std::logic_error);
  EXPECT_NO_THROW(static_cast<void>(f.error_state_engine()));
}

// The heading-only magnetometer (mag_heading_only): a field sample whose dip is 10 deg off the
// reference turns the heading but leaves the tilt's estimate and variance as they were; the 3-D
// field of the same sample tilts it.
TEST(FullFilter, ErrorStateHeadingOnlyMagnetometerNeverTilts) {
  FullSetup setup;
  setup.mag_inclination_rad = math::deg_to_rad(60.0);
  FullTuning heading = tumbling_tuning();
  heading.mag_heading_only = true;
  heading.mag_heading_var_rad2 = 1e-3;
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 2.0, 2.0, -2.0;
  x.segment<3>(kNavPhi) << 0.1, -0.2, 0.3;
  NavModel::StateMatrix P = NavModel::StateMatrix::Identity() * 1e-2;
  const Eigen::Matrix3d R = math::dcm_from_euler(Eigen::Vector3d(x.segment<3>(kNavPhi)));
  const Eigen::Vector3d m_off = math::magnetic_reference_ned(setup.room, math::deg_to_rad(70.0), math::deg_to_rad(5.0));
  const Eigen::Vector3d sample = R.transpose() * m_off;
  FullFilter h(setup, heading), full(setup, tumbling_tuning());
  h.initialise(0, x, P);
  full.initialise(0, x, P);
  const Eigen::Matrix2d tilt_before = h.error_covariance().block<2, 2>(kNavPhi, kNavPhi);
  ASSERT_EQ(h.update_mag(sample).status, UpdateStatus::kAccepted);
  ASSERT_EQ(full.update_mag(sample).status, UpdateStatus::kAccepted);
  const Eigen::Quaterniond q0 = math::quat_from_euler(Eigen::Vector3d(x.segment<3>(kNavPhi)));
  const Eigen::Vector3d turn_h = vector_from_quaternion(h.attitude() * q0.conjugate());
  const Eigen::Vector3d turn_f = vector_from_quaternion(full.attitude() * q0.conjugate());
  EXPECT_LT(turn_h.head<2>().norm(), 1e-12);  // dtheta_x,y untouched (to the quaternion's rounding)
  EXPECT_GT(std::abs(turn_h.z()), 1e-3);     // the heading turned
  EXPECT_GT(turn_f.head<2>().norm(), 1e-3);  // the 3-D field tilts
  const Eigen::Matrix2d tilt_after = h.error_covariance().block<2, 2>(kNavPhi, kNavPhi);
  EXPECT_LT((tilt_after - tilt_before).cwiseAbs().maxCoeff(), 1e-15);  // nor its variance
  EXPECT_LT(full.error_covariance()(kNavPhi, kNavPhi), tilt_before(0, 0));
  EXPECT_EQ(h.stats(kFullMag).accepted, 1u);
}


// full.gyro_scale_sigma: the gyro noise of a step grows by (s |omega|)^2, so one short step at
// 5 rad/s raises the attitude error's variance by (s |omega|)^2 q_sample_period_s dt per axis (its
// error is -R w_g, R orthogonal) over the unscaled filter's; at rest nothing changes; the
// step's noise is restored after it (predict_guarded relies on that); Euler filters refuse it.
TEST(FullFilter, ErrorStateGyroScaleNoiseGrowsWithTheRate) {
  FullTuning plain = tumbling_tuning();
  FullTuning scaled = plain;
  scaled.gyro_scale_sigma = 0.05;
  NavModel::StateVector x = NavModel::StateVector::Zero();
  x.segment<3>(kNavX) << 2.0, 2.0, -2.0;
  const NavModel::StateMatrix P = NavModel::StateMatrix::Identity() * 1e-4;
  const double dt = 1e-3;
  const auto step = [&](const FullTuning& t, const Eigen::Vector3d& gyro) {
    FullFilter f(FullSetup{}, t);
    f.initialise(0, x, P);
    f.predict(1000, gyro, Eigen::Vector3d(0.0, 0.0, -9.81));
    return f;
  };
  const Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  EXPECT_EQ(step(plain, rest).error_covariance(), step(scaled, rest).error_covariance());
  const Eigen::Vector3d turning(3.0, 0.0, 4.0);  // 5 rad/s
  const FullFilter a = step(plain, turning), b = step(scaled, turning);
  const double want = std::pow(0.05 * 5.0, 2) * scaled.q_sample_period_s * dt;
  for (int i = 0; i < 3; ++i) {
    const double grown = b.error_covariance()(kNavPhi + i, kNavPhi + i) - a.error_covariance()(kNavPhi + i, kNavPhi + i);
    EXPECT_NEAR(grown, want, 0.02 * want) << i;
  }
  EXPECT_EQ(b.error_state_engine().model().noise_psd(), scaled.noise_psd());  // restored after the step
  FullTuning euler;
  euler.gyro_scale_sigma = 0.02;  // an option of the error state only
  EXPECT_THROW(FullFilter(FullSetup{}, euler), std::invalid_argument);
  scaled.acc_scale_sigma = -0.1;
  EXPECT_THROW(FullFilter(FullSetup{}, scaled), std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::estimation
