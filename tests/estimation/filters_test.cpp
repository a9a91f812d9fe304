// The AHRS and the full filter on synthetic flights generated here from the models' own
// kinematics and noise: Monte Carlo NEES consistency, bias convergence, initialisation, and the
// sigma of the unobservable direction with X1-Y1-Z1.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "numerics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kG = 9.806;

// ---------------------------------------------------------------------------------------------
// AHRS: truth attitude from SmoothFlight; gyro = omega + bias + noise; the accelerometer follows
// the AHRS's own static model (6-27a..c) so that the filter's model is the truth's.

struct AhrsRunResult {
  std::vector<double> nees;  // at each check time
  Eigen::Vector3d final_bias_error;
  Eigen::Vector3d final_bias_sigma;
};

AhrsRunResult run_ahrs(const AhrsTuning& tuning, std::mt19937_64& rng, double duration_s,
                       int check_every) {
  math::NormalSampler normal;
  const test::SmoothFlight flight(rng);
  const AhrsSetup setup;
  AhrsFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned();
  const AhrsModel::NoiseVector psd = tuning.noise_psd();
  const double dt = 0.005;
  const std::uint64_t dt_us = 5000;
  AhrsModel::StateMatrix P0 = AhrsModel::StateMatrix::Zero();
  P0.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.08 * 0.08, 0.04 * 0.04, 0.04 * 0.04, 0.04 * 0.04;
  AhrsModel::StateVector truth;
  truth << flight.at(0.0).euler_rad, test::draw<3>(Eigen::Vector3d::Zero(),
                                                   Eigen::Matrix3d(P0.bottomRightCorner<3, 3>()),
                                                   rng, normal);
  filter.initialise(0, test::draw<6>(truth, P0, rng, normal), P0);
  AhrsRunResult out;
  const int steps = static_cast<int>(duration_s / dt);
  for (int k = 1; k <= steps; ++k) {
    const test::TruthSample prev = flight.at((k - 1) * dt);
    const Eigen::Vector3d bias = truth.tail<3>();
    const Eigen::Vector3d gyro =
        prev.rate_body_rad_s + bias + test::draw3(psd.head<3>() / dt, rng, normal);
    // Bias random walk with the filter's spectral density.
    truth.tail<3>() += test::draw3(psd.tail<3>() * dt, rng, normal);
    const test::TruthSample now = flight.at(k * dt);
    truth.head<3>() = now.euler_rad;
    filter.predict(static_cast<std::uint64_t>(k) * dt_us, gyro);
    if (k % 2 == 0) {
      const Eigen::Vector3d acc = math::specific_force_at_rest(now.R_ned_body, kG) +
                                  test::draw3(tuning.acc_var, rng, normal);
      filter.update_accel(acc);
      const Eigen::Vector3d mag =
          now.R_ned_body.transpose() * m_ned + test::draw3(tuning.mag_var, rng, normal);
      filter.update_mag(mag);
    }
    if (k % check_every == 0) {
      AhrsModel::StateVector e = filter.state() - truth;
      e(kAhrsPhi) = math::wrap_pi(e(kAhrsPhi));
      e(kAhrsPsi) = math::wrap_pi(e(kAhrsPsi));
      out.nees.push_back(math::nees(e, filter.covariance()));
    }
  }
  out.final_bias_error = filter.state().tail<3>() - truth.tail<3>();
  out.final_bias_sigma = filter.covariance().diagonal().tail<3>().cwiseSqrt();
  return out;
}

template <int N>
void expect_consistent(const std::vector<std::vector<double>>& nees_runs, double min_fraction) {
  const int runs = static_cast<int>(nees_runs.size());
  const std::size_t checks = nees_runs.front().size();
  const math::Interval bounds = math::chi2_average_interval(0.95, N, runs);
  int inside = 0;
  double grand = 0.0;
  for (std::size_t c = 0; c < checks; ++c) {
    double s = 0.0;
    for (const auto& r : nees_runs) s += r[c];
    const double avg = s / runs;
    inside += bounds.contains(avg) ? 1 : 0;
    grand += avg;
  }
  grand /= static_cast<double>(checks);
  EXPECT_GE(inside, min_fraction * static_cast<double>(checks))
      << "ANEES inside [" << bounds.lower << ", " << bounds.upper << "] at " << inside << " of "
      << checks << " times; grand mean " << grand;
  EXPECT_NEAR(grand, N, 0.15 * N);
}

TEST(AhrsFilter, MonteCarloNeesIsConsistentWithTheThesisTuning) {
  std::mt19937_64 rng(31);
  std::vector<std::vector<double>> runs;
  for (int r = 0; r < 50; ++r) runs.push_back(run_ahrs(AhrsTuning{}, rng, 20.0, 40).nees);
  expect_consistent<6>(runs, 0.85);
}

// ---------------------------------------------------------------------------------------------
// Error-state AHRS (formulation mekf): a tumbling truth (random sinusoidal body rates of up to
// 1.5 rad/s on every axis, so the attitude passes through the Euler singularity), integrated with
// the rate held over each step as the filter does; gyro = rate + bias walk + noise from the
// filter's Qc; the accelerometer by the static model; the magnetometer as the reference field
// turned about the vertical by a heading noise of heading_var. The NEES is that of the earth-frame
// rotation error, R_true = Exp(e) R_estimate (mekf_model.hpp), with attitude_error_covariance().

AhrsTuning mekf_test_tuning() {
  AhrsTuning t;
  t.formulation = AhrsFormulation::kMekf;
  t.gyro_noise_var = Eigen::Vector3d::Constant(1e-4);
  t.gyro_bias_walk_var = Eigen::Vector3d::Constant(1e-6);
  t.acc_var = Eigen::Vector3d::Constant(0.01);
  t.mag_disturbance.heading_only = true;
  t.mag_disturbance.heading_var_rad2 = 0.003;
  return t;
}

struct MekfRunResult {
  std::vector<double> nees;  // at each check time
  double max_abs_theta_rad{0.0};
};

/// truth_psd: the noise the gyro is simulated with (default: the filter's own, tuning.noise_psd()).
MekfRunResult run_mekf(const AhrsTuning& tuning, std::mt19937_64& rng, double duration_s, int check_every,
                       const std::optional<AhrsModel::NoiseVector>& truth_psd = std::nullopt) {
  math::NormalSampler normal;
  AhrsSetup setup;
  setup.mag_inclination_rad = math::deg_to_rad(60.0);
  AhrsFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned();
  const AhrsModel::NoiseVector psd = truth_psd.value_or(tuning.noise_psd());
  const double dt = tuning.q_sample_period_s;
  const auto dt_us = static_cast<std::uint64_t>(std::llround(dt * 1e6));
  Eigen::Vector3d amp, freq, phase;
  for (int i = 0; i < 3; ++i) {
    amp(i) = test::uniform(rng, 0.5, 1.5);
    freq(i) = test::uniform(rng, 0.1, 0.5) * 2.0 * std::numbers::pi;
    phase(i) = test::uniform(rng, 0.0, 2.0 * std::numbers::pi);
  }
  const Eigen::Vector3d e0(0.5, 0.3, 2.0);
  Eigen::Quaterniond q_true = math::quat_from_euler(e0);
  Eigen::Vector3d bias = test::draw3(Eigen::Vector3d::Constant(0.01 * 0.01), rng, normal);
  // The initial estimate: the truth perturbed by the initial covariance.
  AhrsModel::StateMatrix P0 = AhrsModel::StateMatrix::Zero();
  P0.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.1 * 0.1, 0.01 * 0.01, 0.01 * 0.01, 0.01 * 0.01;
  AhrsModel::StateVector x0;
  x0 << e0, Eigen::Vector3d::Zero();
  AhrsModel::StateVector truth0 = x0;
  truth0.tail<3>() = bias;
  filter.initialise(0, test::draw<6>(truth0, P0, rng, normal), P0);
  MekfRunResult out;
  const int steps = static_cast<int>(duration_s / dt);
  for (int k = 1; k <= steps; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d rate = amp.cwiseProduct((freq * t + phase).array().sin().matrix());
    q_true = (q_true * quaternion_from_vector(rate * dt)).normalized();
    const Eigen::Vector3d gyro = rate + bias + test::draw3(psd.head<3>() / dt, rng, normal);
    bias += test::draw3(psd.tail<3>() * dt, rng, normal);
    filter.predict(static_cast<std::uint64_t>(k) * dt_us, gyro);
    const Eigen::Matrix3d R = q_true.toRotationMatrix();
    filter.update_accel(math::specific_force_at_rest(R, kG) + test::draw3(tuning.acc_var, rng, normal));
    const double heading_noise = std::sqrt(tuning.mag_disturbance.heading_var_rad2) * normal(rng);
    filter.update_mag(R.transpose() * (Eigen::AngleAxisd(heading_noise, Eigen::Vector3d::UnitZ()) * m_ned));
    out.max_abs_theta_rad = std::max(out.max_abs_theta_rad, std::abs(math::euler_from_quat(q_true)(1)));
    if (k % check_every == 0) {
      const Eigen::Vector3d e = vector_from_quaternion(q_true * filter.attitude().conjugate());
      out.nees.push_back(math::nees(e, filter.attitude_error_covariance()));
    }
  }
  return out;
}

TEST(AhrsFilter, ErrorStateMonteCarloNeesIsConsistentThroughTheEulerSingularity) {
  std::mt19937_64 rng(33);
  std::vector<std::vector<double>> runs;
  double max_theta = 0.0;
  for (int r = 0; r < 40; ++r) {
    const MekfRunResult res = run_mekf(mekf_test_tuning(), rng, 20.0, 20);
    runs.push_back(res.nees);
    max_theta = std::max(max_theta, res.max_abs_theta_rad);
  }
  EXPECT_GT(max_theta, math::deg_to_rad(89.0));  // the runs cross theta = +-90 deg
  expect_consistent<3>(runs, 0.85);
  double grand = 0.0;
  std::size_t n = 0;
  for (const auto& r : runs) {
    for (const double v : r) grand += v;
    n += r.size();
  }
  std::printf("[ figures  ] error-state AHRS: grand attitude ANEES %.3f (3 dof), max |theta| %.1f deg\n",
              grand / static_cast<double>(n), math::rad_to_deg(max_theta));
}

// The same check has the power to fail: a filter that believes its gyro 10x better than the one
// simulated (the truth keeps the tuning's noise) is overconfident beyond the interval.
TEST(AhrsFilter, ErrorStateMonteCarloNeesDetectsAnUnderstatedGyroNoise) {
  std::mt19937_64 rng(34);
  double grand = 0.0;
  std::size_t n = 0;
  for (int r = 0; r < 20; ++r) {
    const AhrsTuning truth_tuning = mekf_test_tuning();
    AhrsTuning filter_tuning = truth_tuning;
    filter_tuning.gyro_noise_var /= 10.0;
    const MekfRunResult res = run_mekf(filter_tuning, rng, 20.0, 20, truth_tuning.noise_psd());
    for (const double v : res.nees) grand += v;
    n += res.nees.size();
  }
  grand /= static_cast<double>(n);
  EXPECT_GT(grand, math::chi2_average_interval(0.95, 3, 20 * 50).upper);
}

TEST(AhrsFilter, ErrorStateRunIsTheSameBitForBitForTheSameSeed) {
  std::mt19937_64 a(5), b(5);
  const MekfRunResult ra = run_mekf(mekf_test_tuning(), a, 5.0, 50);
  const MekfRunResult rb = run_mekf(mekf_test_tuning(), b, 5.0, 50);
  ASSERT_EQ(ra.nees.size(), rb.nees.size());
  for (std::size_t i = 0; i < ra.nees.size(); ++i) EXPECT_EQ(ra.nees[i], rb.nees[i]);
}

TEST(AhrsFilter, GyroBiasesConvergeWithTheReducedRandomWalkOfF2) {
  AhrsTuning tuning;
  tuning.gyro_bias_walk_var = Eigen::Vector3d(0.0008, 0.0008, 0.0003);  // F-2 Q(4:6)
  std::mt19937_64 rng(32);
  double err2 = 0.0, sig2 = 0.0;
  int n = 0;
  for (int r = 0; r < 12; ++r) {
    const AhrsRunResult res = run_ahrs(tuning, rng, 30.0, 1000000);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(res.final_bias_sigma(i), 0.3 * 0.04);  // from 0.04 rad/s initially
      err2 += res.final_bias_error(i) * res.final_bias_error(i);
      sig2 += res.final_bias_sigma(i) * res.final_bias_sigma(i);
      ++n;
    }
  }
  const double ratio = std::sqrt(err2 / n) / std::sqrt(sig2 / n);
  EXPECT_GT(ratio, 0.5);
  EXPECT_LT(ratio, 1.6);
  EXPECT_LT(std::sqrt(err2 / n), 0.01);  // rad/s, vs 0.04 initially
}

TEST(AhrsFilter, InitialisesFromSamplesAtRest) {
  const AhrsSetup setup;
  AhrsFilter filter(setup);
  const double phi = 0.2, theta = -0.3, psi = 2.5;
  const Eigen::Matrix3d R = math::dcm_from_euler(phi, theta, psi);
  filter.initialise_from_samples(1000, math::specific_force_at_rest(R, kG),
                                 3.7 * (R.transpose() * setup.reference_ned()), 100);
  EXPECT_NEAR(filter.state()(kAhrsPhi), phi, 1e-12);
  EXPECT_NEAR(filter.state()(kAhrsTheta), theta, 1e-12);
  EXPECT_NEAR(filter.state()(kAhrsPsi), psi, 1e-12);
  EXPECT_EQ(filter.time_us(), 1000u);
  EXPECT_GT(filter.covariance()(kAhrsPsi, kAhrsPsi), 0.0);
  EXPECT_THROW(filter.predict(999, Eigen::Vector3d::Zero()), std::invalid_argument);
  AhrsFilter fresh(setup);
  EXPECT_THROW(fresh.predict(0, Eigen::Vector3d::Zero()), std::logic_error);
}

// ---------------------------------------------------------------------------------------------
// Full filter: truth from SmoothFlight (p, V, eta), biases random walks with the filter's Qc,
// IMU = truth + bias + white noise, mag, and the six IR ranges from the exact ray geometry.

struct FullRunResult {
  std::vector<double> nees;
  std::vector<double> nis_ir;  // per check: mean NIS of the IR updates since the last check
  NavModel::StateVector final_error;
  NavModel::StateVector final_sigma;
};

FullRunResult run_full(const FullTuning& tuning, std::mt19937_64& rng, double duration_s,
                       int check_every, IrMask mask = kAllIr) {
  math::NormalSampler normal;
  const FullSetup setup;
  const test::SmoothFlight flight(rng, setup.room);
  FullFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned();
  const NavModel::NoiseVector psd = tuning.noise_psd();
  const double dt = 0.005;
  const std::uint64_t dt_us = 5000;
  NavModel::StateMatrix P0 = NavModel::StateMatrix::Zero();
  P0.diagonal() << 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.05, 0.05, 0.08, 0.04, 0.04, 0.04;
  P0.diagonal() = P0.diagonal().cwiseAbs2();
  const test::TruthSample s0 = flight.at(0.0);
  NavModel::StateVector truth;
  truth << s0.position_ned_m, s0.velocity_body_m_s, Eigen::Vector3d::Zero(), s0.euler_rad,
      Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_acc = test::draw3(P0.diagonal().segment<3>(kNavBiasAx), rng, normal);
  Eigen::Vector3d bias_gyro = test::draw3(P0.diagonal().segment<3>(kNavBiasP), rng, normal);
  truth.segment<3>(kNavBiasAx) = bias_acc;
  truth.segment<3>(kNavBiasP) = bias_gyro;
  filter.initialise(0, test::draw<15>(truth, P0, rng, normal), P0);
  FullRunResult out;
  double nis_sum = 0.0;
  int nis_n = 0;
  const int steps = static_cast<int>(duration_s / dt);
  for (int k = 1; k <= steps; ++k) {
    const test::TruthSample prev = flight.at((k - 1) * dt);
    const Eigen::Vector3d gyro =
        prev.rate_body_rad_s + bias_gyro + test::draw3(psd.segment<3>(kNavNoiseGyro) / dt, rng, normal);
    const Eigen::Vector3d acc = prev.specific_force_body_m_s2 + bias_acc +
                                test::draw3(psd.segment<3>(kNavNoiseAcc) / dt, rng, normal);
    bias_gyro += test::draw3(psd.segment<3>(kNavNoiseGyroWalk) * dt, rng, normal);
    bias_acc += test::draw3(psd.segment<3>(kNavNoiseAccWalk) * dt, rng, normal);
    const test::TruthSample now = flight.at(k * dt);
    truth << now.position_ned_m, now.velocity_body_m_s, bias_acc, now.euler_rad, bias_gyro;
    filter.predict(static_cast<std::uint64_t>(k) * dt_us, gyro, acc);
    if (k % 2 == 0) {
      filter.update_mag(now.R_ned_body.transpose() * m_ned +
                        test::draw3(tuning.mag_var, rng, normal));
    }
    // IR at 50 Hz, the three axes staggered (multi-rate, any subset).
    for (int s = 0; s < 6; ++s) {
      if (!(mask & (1u << s)) || k % 4 != s / 2) continue;
      const auto sensor = static_cast<math::IrSensor>(s);
      const auto hit = math::first_hit(
          setup.room,
          Eigen::Vector3d(now.position_ned_m +
                          now.R_ned_body * setup.ir_offsets_body_m[static_cast<std::size_t>(s)]),
          Eigen::Vector3d(now.R_ned_body * math::ir_axis_body(sensor)));
      const double z = hit.distance_m + std::sqrt(tuning.ir_var_m2[static_cast<std::size_t>(s)]) * normal(rng);
      const UpdateResult r = filter.update_ir(s, z);
      if (r.status == UpdateStatus::kAccepted) {
        nis_sum += r.nis;
        ++nis_n;
      }
    }
    if (k % check_every == 0) {
      NavModel::StateVector e = filter.state() - truth;
      e(kNavPhi) = math::wrap_pi(e(kNavPhi));
      e(kNavPsi) = math::wrap_pi(e(kNavPsi));
      out.nees.push_back(math::nees(e, filter.covariance()));
      out.nis_ir.push_back(nis_n > 0 ? nis_sum / nis_n : 0.0);
      nis_sum = 0.0;
      nis_n = 0;
    }
  }
  out.final_error = filter.state() - truth;
  out.final_error(kNavPsi) = math::wrap_pi(out.final_error(kNavPsi));
  out.final_sigma = filter.covariance().diagonal().cwiseSqrt();
  return out;
}

// 50 runs x 15 s: ANEES in the 95 % interval at >= 85 % of the checks, mean IR NIS ~1.
void expect_full_monte_carlo_consistent(const FullTuning& tuning) {
  std::mt19937_64 rng(41);
  std::vector<std::vector<double>> nees_runs;
  double nis_total = 0.0;
  int nis_n = 0;
  for (int r = 0; r < 50; ++r) {
    const FullRunResult res = run_full(tuning, rng, 15.0, 40);
    nees_runs.push_back(res.nees);
    for (double v : res.nis_ir) {
      nis_total += v;
      ++nis_n;
    }
  }
  expect_consistent<15>(nees_runs, 0.85);
  // Mean IR NIS (1 dof): ~1 when R and the predicted covariance are right.
  EXPECT_NEAR(nis_total / nis_n, 1.0, 0.1);
}

TEST(FullFilter, MonteCarloNeesAndIrNisAreConsistentWithTheThesisTuning) {
  expect_full_monte_carlo_consistent(FullTuning{});
}

TEST(FullFilter, UnscentedEngineMonteCarloNeesAndIrNisAreConsistent) {
  FullTuning tuning;
  tuning.engine = FilterEngine::kUkf;
  expect_full_monte_carlo_consistent(tuning);
}

// The error-state formulation on the same flights and thesis tuning: the Euler view it shows
// (the nominal, the error covariance mapped to first order) passes the same test.
TEST(FullFilter, ErrorStateMonteCarloNeesAndIrNisAreConsistentWithTheThesisTuning) {
  FullTuning tuning;
  tuning.formulation = FullFormulation::kMekf;
  expect_full_monte_carlo_consistent(tuning);
}

// And on the unscented engine (the sigma points of the error around the nominal).
TEST(FullFilter, ErrorStateUnscentedMonteCarloNeesAndIrNisAreConsistentWithTheThesisTuning) {
  FullTuning tuning;
  tuning.formulation = FullFormulation::kMekf;
  tuning.engine = FilterEngine::kUkf;
  expect_full_monte_carlo_consistent(tuning);
}

TEST(FullFilter, BiasesConvergeWithTheReducedRandomWalkOfH7) {
  FullTuning tuning;
  tuning.gyro_bias_walk_var = Eigen::Vector3d(0.0008, 0.0008, 0.0003);  // H-7 Q(4:6)
  tuning.acc_bias_walk_var = Eigen::Vector3d(0.01, 0.01, 0.01);         // H-7 Q(10:12)
  std::mt19937_64 rng(42);
  double gyro_err2 = 0.0, gyro_sig2 = 0.0, acc_err2 = 0.0, acc_sig2 = 0.0;
  int n = 0;
  for (int r = 0; r < 12; ++r) {
    const FullRunResult res = run_full(tuning, rng, 30.0, 1000000);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(res.final_sigma(kNavBiasP + i), 0.3 * 0.04);
      EXPECT_LT(res.final_sigma(kNavBiasAx + i), 0.5 * 0.2);
      gyro_err2 += std::pow(res.final_error(kNavBiasP + i), 2);
      gyro_sig2 += std::pow(res.final_sigma(kNavBiasP + i), 2);
      acc_err2 += std::pow(res.final_error(kNavBiasAx + i), 2);
      acc_sig2 += std::pow(res.final_sigma(kNavBiasAx + i), 2);
      ++n;
    }
  }
  EXPECT_GT(std::sqrt(gyro_err2 / gyro_sig2), 0.5);
  EXPECT_LT(std::sqrt(gyro_err2 / gyro_sig2), 1.6);
  EXPECT_GT(std::sqrt(acc_err2 / acc_sig2), 0.5);
  EXPECT_LT(std::sqrt(acc_err2 / acc_sig2), 1.6);
}

TEST(FullFilter, InitialisesFromSamplesAtRest) {
  const FullSetup setup;
  FullFilter filter(setup);
  const Eigen::Vector3d euler(0.05, -0.04, 0.3);
  const Eigen::Vector3d p(1.2, 2.7, -1.1);
  const Eigen::Matrix3d R = math::dcm_from_euler(euler(0), euler(1), euler(2));
  FullFilter::Ranges ranges;
  for (int s = 0; s < 6; ++s) {
    if (s == 3) continue;  // Y2 missing: y from Y1 alone
    const auto sensor = static_cast<math::IrSensor>(s);
    const Eigen::Vector3d off = setup.ir_offsets_body_m[static_cast<std::size_t>(s)];
    ranges[static_cast<std::size_t>(s)] =
        math::ir_range_to_wall(setup.room, ir_own_wall(sensor), sensor, p, R, off);
  }
  filter.initialise_from_samples(0, math::specific_force_at_rest(R, kG),
                                 R.transpose() * setup.reference_ned(), ranges, 50);
  EXPECT_LT((filter.state().segment<3>(kNavPhi) - euler).norm(), 1e-12);
  EXPECT_LT((filter.state().segment<3>(kNavX) - p).norm(), 1e-12);
  EXPECT_EQ(filter.state().segment<3>(kNavU), Eigen::Vector3d::Zero());
  // Without any z range: the room's centre with the room's spread.
  ranges[4].reset();
  ranges[5].reset();
  filter.initialise_from_samples(0, math::specific_force_at_rest(R, kG),
                                 R.transpose() * setup.reference_ned(), ranges, 50);
  EXPECT_NEAR(filter.state()(kNavZ), -2.0, 1e-12);
  EXPECT_NEAR(std::sqrt(filter.covariance()(kNavZ, kNavZ)), 4.0 / std::sqrt(12.0), 1e-12);
  EXPECT_THROW(filter.update_ir(6, 1.0), std::out_of_range);
}

TEST(FullFilter, WithX1Y1Z1TheUnobservableDirectionDoesNotShrink) {
  // A static, tilted vehicle with biases: F and H constant, so the weakest direction v of W is
  // truly unobservable with X1-Y1-Z1 (rank 14), and v^T P v cannot fall; with six sensors it does.
  const FullSetup setup;
  NavModel::StateVector x;
  x << 1.7, 2.2, -1.8, 0, 0, 0, 0.1, -0.05, 0.08, 0.12, -0.08, 0.25, 0.02, -0.03, 0.015;
  const Eigen::Matrix3d R = math::dcm_from_euler(x(kNavPhi), x(kNavTheta), x(kNavPsi));
  NavModel::InputVector u;
  u << x.segment<3>(kNavBiasP), math::specific_force_at_rest(R, kG) + x.segment<3>(kNavBiasAx);
  const ObservabilityReport three = full_observability(setup, x, u, parse_ir_mask("X1,Y1,Z1"));
  ASSERT_EQ(three.rank, 14);
  ASSERT_EQ(full_observability(setup, x, u, kAllIr).rank, 15);
  const Eigen::VectorXd v = three.weakest_direction;
  FullTuning tuning;
  // Small process noise so that the growth of v^T P v from Q does not hide a reduction.
  tuning.gyro_bias_walk_var.setConstant(1e-8);
  tuning.acc_bias_walk_var.setConstant(1e-8);
  std::mt19937_64 rng(43);
  math::NormalSampler normal;
  for (IrMask mask : {parse_ir_mask("X1,Y1,Z1"), kAllIr}) {
    FullFilter filter(setup, tuning);
    NavModel::StateMatrix P0 = NavModel::StateMatrix::Zero();
    P0.diagonal().setConstant(0.01);
    filter.initialise(0, x, P0);
    const double sigma0 = std::sqrt(v.dot(P0 * v));
    for (int k = 1; k <= 8000; ++k) {
      filter.predict(static_cast<std::uint64_t>(k) * 5000, u.head<3>(), u.tail<3>());
      if (k % 2 == 0) {
        filter.update_mag(R.transpose() * setup.reference_ned() +
                          test::draw3(tuning.mag_var, rng, normal));
      }
      for (int s = 0; s < 6; ++s) {
        if (!(mask & (1u << s)) || k % 4 != 0) continue;
        const auto sensor = static_cast<math::IrSensor>(s);
        const double d = math::ir_range_to_wall(setup.room, ir_own_wall(sensor), sensor,
                                                Eigen::Vector3d(x.head<3>()), R,
                                                setup.ir_offsets_body_m[static_cast<std::size_t>(s)]);
        filter.update_ir(s, d + 0.1 * normal(rng));
      }
    }
    const double sigma = std::sqrt(v.dot(filter.covariance() * v));
    // Other directions with the same units shrink a lot in both cases (e.g. the position).
    const double sigma_x = std::sqrt(filter.covariance()(kNavX, kNavX));
    EXPECT_LT(sigma_x, 0.5 * std::sqrt(P0(kNavX, kNavX)));
    if (mask == kAllIr) {
      EXPECT_LT(sigma, 0.7 * sigma0) << "six sensors: sigma0 " << sigma0;
    } else {
      // Not exactly 1: the filter linearises at its estimate, not at the truth where v was found.
      EXPECT_GT(sigma, 0.9 * sigma0) << "X1-Y1-Z1: sigma0 " << sigma0;
    }
    std::printf("unobservable-direction sigma %s: %.4f -> %.4f\n", ir_mask_name(mask).c_str(), sigma0, sigma);
  }
}


TEST(BothFilters, AccelerometerBiasAndMotionBiasTheAhrsButNotTheFullFilter) {
  // The thesis's finding (6-3-3, 6-4-3): on one flight with the same samples, the AHRS (static
  // accelerometer model) has biased roll/pitch, the full filter estimates the bias and the motion.
  const FullSetup setup;
  AhrsSetup ahrs_setup;
  ahrs_setup.room = setup.room;
  std::mt19937_64 rng(44);
  math::NormalSampler normal;
  const test::SmoothFlight flight(rng, setup.room);
  // The reduced walks of F-2 / H-7 (the biases here are constant); the same noise for both.
  FullTuning ft;
  ft.gyro_bias_walk_var = Eigen::Vector3d(0.0008, 0.0008, 0.0003);
  ft.acc_bias_walk_var = Eigen::Vector3d(0.01, 0.01, 0.01);
  AhrsTuning at;
  at.gyro_bias_walk_var = ft.gyro_bias_walk_var;
  const NavModel::NoiseVector psd = ft.noise_psd();
  const Eigen::Vector3d bias_acc(0.0981, 0.0981, 0.0981);  // 1 bit
  const Eigen::Vector3d bias_gyro(0.0275, 0.0288, 0.0181);  // 1 bit
  const test::TruthSample s0 = flight.at(0.0);
  FullFilter full(setup, ft);
  AhrsFilter ahrs(ahrs_setup, at);
  NavModel::StateVector x0 = NavModel::StateVector::Zero();
  x0 << s0.position_ned_m, s0.velocity_body_m_s, Eigen::Vector3d::Zero(), s0.euler_rad,
      Eigen::Vector3d::Zero();
  NavModel::StateMatrix P0 = NavModel::StateMatrix::Zero();
  P0.diagonal() << 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.05, 0.05, 0.08, 0.05, 0.05, 0.05;
  P0.diagonal() = P0.diagonal().cwiseAbs2();
  full.initialise(0, x0, P0);
  AhrsModel::StateVector a0;
  a0 << s0.euler_rad, Eigen::Vector3d::Zero();
  ahrs.initialise(0, a0, AhrsModel::StateMatrix(
                             P0.block<6, 6>(kNavPhi, kNavPhi)));
  const double dt = 0.005;
  double se_full = 0.0, se_ahrs = 0.0;
  Eigen::Vector2d mean_full = Eigen::Vector2d::Zero(), mean_ahrs = Eigen::Vector2d::Zero();
  int n = 0;
  for (int k = 1; k <= 6000; ++k) {
    const test::TruthSample prev = flight.at((k - 1) * dt);
    const Eigen::Vector3d gyro =
        prev.rate_body_rad_s + bias_gyro + test::draw3(psd.segment<3>(kNavNoiseGyro) / dt, rng, normal);
    const Eigen::Vector3d acc = prev.specific_force_body_m_s2 + bias_acc +
                                test::draw3(psd.segment<3>(kNavNoiseAcc) / dt, rng, normal);
    const test::TruthSample now = flight.at(k * dt);
    const std::uint64_t t = static_cast<std::uint64_t>(k) * 5000;
    full.predict(t, gyro, acc);
    ahrs.predict(t, gyro);
    if (k % 2 == 0) {
      const Eigen::Vector3d mag = now.R_ned_body.transpose() * setup.reference_ned() +
                                  test::draw3(ft.mag_var, rng, normal);
      full.update_mag(mag);
      ahrs.update_mag(mag);
      ahrs.update_accel(acc);
    }
    for (int s = 0; s < 6; ++s) {
      if (k % 4 != s / 2) continue;
      const auto sensor = static_cast<math::IrSensor>(s);
      const auto hit = math::first_hit(
          setup.room,
          Eigen::Vector3d(now.position_ned_m +
                          now.R_ned_body * setup.ir_offsets_body_m[static_cast<std::size_t>(s)]),
          Eigen::Vector3d(now.R_ned_body * math::ir_axis_body(sensor)));
      full.update_ir(s, hit.distance_m + 0.1 * normal(rng));
    }
    if (k > 2000) {  // after 10 s
      for (int i = 0; i < 2; ++i) {
        const double ef = full.state()(kNavPhi + i) - now.euler_rad(i);
        const double ea = ahrs.state()(kAhrsPhi + i) - now.euler_rad(i);
        se_full += ef * ef;
        se_ahrs += ea * ea;
        mean_full(i) += ef;
        mean_ahrs(i) += ea;
      }
      ++n;
    }
  }
  const double rmse_full = std::sqrt(se_full / (2 * n));
  const double rmse_ahrs = std::sqrt(se_ahrs / (2 * n));
  mean_full /= n;
  mean_ahrs /= n;
  std::printf("roll/pitch after 10 s: RMSE AHRS %.4f rad, full %.4f rad (ratio %.2f); mean error "
              "AHRS [%.4f %.4f], full [%.4f %.4f] rad\n",
              rmse_ahrs, rmse_full, rmse_ahrs / rmse_full, mean_ahrs(0), mean_ahrs(1),
              mean_full(0), mean_full(1));
  EXPECT_LT(rmse_full, 0.8 * rmse_ahrs);
  // The AHRS's angles carry the bias (~b/g = 0.01 rad); the full filter's do not.
  EXPECT_LT(mean_full.norm(), 0.5 * mean_ahrs.norm());
  // The full filter's accelerometer-bias estimate has found the 1-bit bias.
  EXPECT_LT((full.state().segment<3>(kNavBiasAx) - bias_acc).norm(), 0.1);
}

}  // namespace
}  // namespace quadnav::estimation
