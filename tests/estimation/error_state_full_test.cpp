// The error-state full filter (`full.formulation: mekf`, nav_mekf_model.hpp) on tumbling flights
// generated here: the attitude driven by sinusoidal body rates of up to 1.5 rad/s from a start at
// theta = 0.3 rad, so that many runs come within a few degrees of theta = +-90 deg where the Euler state (6-29) is
// singular, the position a sum of sinusoids inside the room; gyro and accelerometer are the truth
// plus biases (random walks with the filter's own Qc) and white noise, the magnetometer and the
// six IR ranges (the exact ray from each sensor's App. C mounting point to the first wall it meets)
// are the truth plus white noise of the filter's R. Monte Carlo NEES of the 15-state error
// [dp, dv (NED), dlambda_A, dtheta, dlambda_g] against its covariance, a negative control with a
// wrong Q, and the same output for the same seed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kG = 9.806;

/// A tuning whose noise keeps the errors small enough for the first-order filter (the thesis's
/// H-1 values let the biases wander by 0.1 rad/s in 20 s); the IR gate drops the rare range whose
/// ray the truth sends to another wall than the estimate does (a corner within the error).
FullTuning tumbling_tuning() {
  FullTuning t;
  t.formulation = FullFormulation::kMekf;
  t.gyro_noise_var = Eigen::Vector3d::Constant(1e-4);
  t.gyro_bias_walk_var = Eigen::Vector3d::Constant(1e-6);
  t.acc_noise_var = Eigen::Vector3d::Constant(0.01);
  t.acc_bias_walk_var = Eigen::Vector3d::Constant(1e-4);
  t.mag_var = Eigen::Vector3d::Constant(1e-4);
  t.ir_var_m2.fill(0.0025);
  for (auto& g : t.ir_gates) g.enabled = true;
  return t;
}

struct TumblingResult {
  std::vector<double> nees;  // at each check time (15 dof)
  double max_abs_theta_rad{0.0};
  double final_position_error_m{0.0};
  double final_attitude_error_rad{0.0};
};

/// truth_psd: the noise the IMU is simulated with (default: the filter's own, tuning.noise_psd()).
TumblingResult run_tumbling(const FullTuning& tuning, std::mt19937_64& rng, double duration_s, int check_every,
                            const std::optional<NavModel::NoiseVector>& truth_psd = std::nullopt) {
  math::NormalSampler normal;
  FullSetup setup;
  setup.mag_inclination_rad = math::deg_to_rad(60.0);  // every component of the field matters
  FullFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned();
  const NavModel::NoiseVector psd = truth_psd.value_or(tuning.noise_psd());
  const double dt = 0.005;
  const std::uint64_t dt_us = 5000;
  Eigen::Vector3d amp, freq, phase, p_amp, p_freq, p_phase;
  for (int i = 0; i < 3; ++i) {
    amp(i) = test::uniform(rng, 0.5, 1.5);
    freq(i) = test::uniform(rng, 0.1, 0.5) * 2.0 * std::numbers::pi;
    phase(i) = test::uniform(rng, 0.0, 2.0 * std::numbers::pi);
    p_amp(i) = test::uniform(rng, 0.2, 0.6);
    p_freq(i) = test::uniform(rng, 0.1, 0.3) * 2.0 * std::numbers::pi;
    p_phase(i) = test::uniform(rng, 0.0, 2.0 * std::numbers::pi);
  }
  const Eigen::Vector3d p0(0.5 * setup.room.x_room_m, 0.5 * setup.room.y_room_m, -0.5 * setup.room.z_room_m);
  const auto position = [&](double t) {
    return Eigen::Vector3d(p0 + p_amp.cwiseProduct((p_freq * t + p_phase).array().sin().matrix()));
  };
  const auto velocity = [&](double t) {
    return Eigen::Vector3d(p_amp.cwiseProduct(p_freq).cwiseProduct((p_freq * t + p_phase).array().cos().matrix()));
  };
  const auto acceleration = [&](double t) {
    return Eigen::Vector3d(
        -p_amp.cwiseProduct(p_freq.cwiseAbs2()).cwiseProduct((p_freq * t + p_phase).array().sin().matrix()));
  };
  const Eigen::Vector3d e0(0.5, 0.3, 2.0);
  Eigen::Quaterniond q_true = math::quat_from_euler(e0);
  NavModel::StateMatrix P0 = NavModel::StateMatrix::Zero();
  P0.diagonal() << 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.03, 0.03, 0.05, 0.005, 0.005, 0.005;
  P0.diagonal() = P0.diagonal().cwiseAbs2();
  Eigen::Vector3d bias_acc = test::draw3(P0.diagonal().segment<3>(kNavBiasAx), rng, normal);
  Eigen::Vector3d bias_gyro = test::draw3(P0.diagonal().segment<3>(kNavBiasP), rng, normal);
  NavModel::StateVector truth0;
  truth0 << position(0.0), q_true.toRotationMatrix().transpose() * velocity(0.0), bias_acc, e0, bias_gyro;
  filter.initialise(0, test::draw<15>(truth0, P0, rng, normal), P0);
  TumblingResult out;
  const int steps = static_cast<int>(duration_s / dt);
  for (int k = 1; k <= steps; ++k) {
    const double t = k * dt;
    // The rate of the step (held over it, as the filter holds the sample) and the specific force
    // at its mid-point attitude and time.
    const Eigen::Vector3d rate = amp.cwiseProduct((freq * t + phase).array().sin().matrix());
    const Eigen::Matrix3d R_mid = (q_true * quaternion_from_vector(0.5 * dt * rate)).toRotationMatrix();
    const Eigen::Vector3d force = R_mid.transpose() * (acceleration(t - 0.5 * dt) - math::gravity_ned(kG));
    q_true = (q_true * quaternion_from_vector(rate * dt)).normalized();
    const Eigen::Vector3d gyro = rate + bias_gyro + test::draw3(psd.segment<3>(kNavNoiseGyro) / dt, rng, normal);
    const Eigen::Vector3d acc = force + bias_acc + test::draw3(psd.segment<3>(kNavNoiseAcc) / dt, rng, normal);
    bias_gyro += test::draw3(psd.segment<3>(kNavNoiseGyroWalk) * dt, rng, normal);
    bias_acc += test::draw3(psd.segment<3>(kNavNoiseAccWalk) * dt, rng, normal);
    filter.predict(static_cast<std::uint64_t>(k) * dt_us, gyro, acc);
    const Eigen::Matrix3d R = q_true.toRotationMatrix();
    const Eigen::Vector3d p = position(t);
    if (k % 2 == 0) filter.update_mag(R.transpose() * m_ned + test::draw3(tuning.mag_var, rng, normal));
    // IR at 50 Hz, the three axes staggered, as tests/estimation/filters_test.cpp.
    for (int s = 0; s < 6; ++s) {
      if (k % 4 != s / 2) continue;
      const auto us = static_cast<std::size_t>(s);
      const auto sensor = static_cast<math::IrSensor>(s);
      const auto hit = math::first_hit(setup.room, Eigen::Vector3d(p + R * setup.ir_offsets_body_m[us]),
                                       Eigen::Vector3d(R * math::ir_axis_body(sensor)));
      filter.update_ir(s, hit.distance_m + std::sqrt(tuning.ir_var_m2[us]) * normal(rng));
    }
    out.max_abs_theta_rad = std::max(out.max_abs_theta_rad, std::abs(math::euler_from_quat(q_true)(1)));
    const Eigen::Vector3d dtheta = vector_from_quaternion(q_true * filter.attitude().conjugate());
    if (k % check_every == 0) {
      const NavModel::StateVector& x = filter.state();
      NavModel::StateVector e;
      e << p - x.segment<3>(kNavX), velocity(t) - filter.velocity_ned(), bias_acc - x.segment<3>(kNavBiasAx), dtheta,
          bias_gyro - x.segment<3>(kNavBiasP);
      out.nees.push_back(math::nees(e, filter.error_covariance()));
    }
    out.final_position_error_m = (p - filter.state().segment<3>(kNavX)).norm();
    out.final_attitude_error_rad = dtheta.norm();
  }
  return out;
}

double grand_mean(const std::vector<std::vector<double>>& runs) {
  double s = 0.0;
  std::size_t n = 0;
  for (const auto& r : runs) {
    for (const double v : r) s += v;
    n += r.size();
  }
  return s / static_cast<double>(n);
}

// 40 runs x 20 s: the average NEES over the runs inside its 95 % interval at >= 85 % of the check
// times and the grand mean within 15 % of 15, as the Euler filter's test (filters_test.cpp); every
// run ends on the truth although most pass theta = +-90 deg.
TEST(FullFilter, ErrorStateMonteCarloNeesIsConsistentThroughTheEulerSingularity) {
  std::mt19937_64 rng(51);
  constexpr int kRuns = 40;
  std::vector<std::vector<double>> runs;
  int singular_runs = 0;
  double max_theta = 0.0, worst_position = 0.0, worst_attitude = 0.0;
  for (int r = 0; r < kRuns; ++r) {
    const TumblingResult res = run_tumbling(tumbling_tuning(), rng, 20.0, 20);
    runs.push_back(res.nees);
    singular_runs += res.max_abs_theta_rad > math::deg_to_rad(85.0) ? 1 : 0;
    max_theta = std::max(max_theta, res.max_abs_theta_rad);
    worst_position = std::max(worst_position, res.final_position_error_m);
    worst_attitude = std::max(worst_attitude, res.final_attitude_error_rad);
  }
  // The flights do reach the singularity: a quarter of them within 5 deg of it, one within 1 deg.
  EXPECT_GE(singular_runs, kRuns / 4);
  EXPECT_GT(max_theta, math::deg_to_rad(89.0));
  const math::Interval bounds = math::chi2_average_interval(0.95, 15, kRuns);
  const std::size_t checks = runs.front().size();
  int inside = 0;
  for (std::size_t c = 0; c < checks; ++c) {
    double s = 0.0;
    for (const auto& r : runs) s += r[c];
    inside += bounds.contains(s / kRuns) ? 1 : 0;
  }
  const double grand = grand_mean(runs);
  EXPECT_GE(inside, 0.85 * static_cast<double>(checks))
      << "ANEES inside [" << bounds.lower << ", " << bounds.upper << "] at " << inside << " of " << checks;
  EXPECT_NEAR(grand, 15.0, 0.15 * 15.0);
  // Never diverging: at the end of every run within a few sigma of the ranges' 5 cm and well
  // under a degree.
  EXPECT_LT(worst_position, 0.1);
  EXPECT_LT(worst_attitude, math::deg_to_rad(2.0));
  std::printf("[ figures  ] error-state full filter: grand ANEES %.2f (15 dof), %d of %d runs past |theta| 85 deg, "
              "max |theta| %.2f deg, %d of %zu checks inside [%.2f, %.2f], worst final error %.3f m, %.2f deg\n",
              grand, singular_runs, kRuns, math::rad_to_deg(max_theta), inside, checks, bounds.lower, bounds.upper, worst_position,
              math::rad_to_deg(worst_attitude));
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
    runs.push_back(run_tumbling(filter_tuning, rng, 20.0, 20, truth_tuning.noise_psd()).nees);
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

TEST(FullFilter, ErrorStateNeedsTheEkfEngineAndTheExactRays) {
  FullTuning t = tumbling_tuning();
  t.engine = FilterEngine::kUkf;
  EXPECT_THROW(FullFilter(FullSetup{}, t), std::invalid_argument);
  t = tumbling_tuning();
  t.ir_form = IrModelForm::kSmallAngle;
  EXPECT_THROW(FullFilter(FullSetup{}, t), std::invalid_argument);
  FullTuning euler;
  euler.mag_heading_only = true;  // an option of the error state only
  EXPECT_THROW(FullFilter(FullSetup{}, euler), std::invalid_argument);
  const FullFilter f(FullSetup{}, tumbling_tuning());
  EXPECT_THROW(static_cast<void>(f.engine()), std::logic_error);
  EXPECT_THROW(static_cast<void>(f.core()), std::logic_error);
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

}  // namespace
}  // namespace quadnav::estimation
