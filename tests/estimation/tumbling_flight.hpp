#pragma once
// The tumbling flights of the error-state full filter's tests (error_state_full_test.cpp,
// error_state_full_ukf_test.cpp): the attitude driven by sinusoidal body rates (amplitudes
// 0.5..1.5 rad/s times rate_scale) or by one constant rate, the position a sum of sinusoids inside
// the room; gyro and accelerometer are the truth plus biases (random walks with the filter's own
// Qc, or truth_psd) and white noise, the magnetometer and the six IR ranges (the exact ray from
// each sensor's App. C mounting point to the first wall it meets) are the truth plus white noise
// of the filter's R. The truth and every sensor sample come from rng alone, so two filters run
// from equal seeds see the same data.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation::test {

/// A tuning whose noise keeps the errors small enough for the first-order filter (the thesis's
/// H-1 values let the biases wander by 0.1 rad/s in 20 s); the IR gate drops the rare range whose
/// ray the truth sends to another wall than the estimate does (a corner within the error).
inline FullTuning tumbling_tuning(FilterEngine engine = FilterEngine::kEkf) {
  FullTuning t;
  t.formulation = FullFormulation::kMekf;
  t.engine = engine;
  t.gyro_noise_var = Eigen::Vector3d::Constant(1e-4);
  t.gyro_bias_walk_var = Eigen::Vector3d::Constant(1e-6);
  t.acc_noise_var = Eigen::Vector3d::Constant(0.01);
  t.acc_bias_walk_var = Eigen::Vector3d::Constant(1e-4);
  t.mag_var = Eigen::Vector3d::Constant(1e-4);
  t.ir_var_m2.fill(0.0025);
  for (auto& g : t.ir_gates) g.enabled = true;
  return t;
}

struct TumblingOptions {
  std::optional<NavModel::NoiseVector> truth_psd{};  // the IMU's noise; default: the filter's own
  double rate_scale{1.0};                            // the sinusoidal rates' amplitudes times this
  std::optional<Eigen::Vector3d> constant_rate_rad_s{};  // instead of the sinusoids
  Eigen::Vector3d initial_euler_rad{0.5, 0.3, 2.0};
  double settle_s{1.0};  // TumblingResult::max_attitude_error_rad counts from here (P0 worked off)
};

struct TumblingResult {
  std::vector<double> nees;                    // at each check time (15 dof)
  std::vector<NavModel::StateVector> errors;   // truth - estimate [dp, dv, dlambda_A, dtheta, dlambda_g]
  std::vector<NavModel::StateMatrix> P;        // error_covariance() at the same times
  double max_abs_theta_rad{0.0};
  double max_tilt_rad{0.0};  // largest angle between the body z axis and the down axis
  double max_attitude_error_rad{0.0};  // over every step from options.settle_s
  double final_position_error_m{0.0};
  double final_attitude_error_rad{0.0};
  std::uint64_t ir_accepted{0}, ir_ambiguous{0};
};

inline TumblingResult run_tumbling(const FullTuning& tuning, std::mt19937_64& rng, double duration_s,
                                   int check_every, const TumblingOptions& options = {}) {
  constexpr double kG = 9.806;
  math::NormalSampler normal;
  FullSetup setup;
  setup.mag_inclination_rad = math::deg_to_rad(60.0);  // every component of the field matters
  FullFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned();
  const NavModel::NoiseVector psd = options.truth_psd.value_or(tuning.noise_psd());
  const double dt = 0.005;
  const std::uint64_t dt_us = 5000;
  Eigen::Vector3d amp, freq, phase, p_amp, p_freq, p_phase;
  for (int i = 0; i < 3; ++i) {
    amp(i) = options.rate_scale * uniform(rng, 0.5, 1.5);
    freq(i) = uniform(rng, 0.1, 0.5) * 2.0 * std::numbers::pi;
    phase(i) = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    p_amp(i) = uniform(rng, 0.2, 0.6);
    p_freq(i) = uniform(rng, 0.1, 0.3) * 2.0 * std::numbers::pi;
    p_phase(i) = uniform(rng, 0.0, 2.0 * std::numbers::pi);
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
  const Eigen::Vector3d e0 = options.initial_euler_rad;
  Eigen::Quaterniond q_true = math::quat_from_euler(e0);
  NavModel::StateMatrix P0 = NavModel::StateMatrix::Zero();
  P0.diagonal() << 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.03, 0.03, 0.05, 0.005, 0.005, 0.005;
  P0.diagonal() = P0.diagonal().cwiseAbs2();
  Eigen::Vector3d bias_acc = draw3(P0.diagonal().segment<3>(kNavBiasAx), rng, normal);
  Eigen::Vector3d bias_gyro = draw3(P0.diagonal().segment<3>(kNavBiasP), rng, normal);
  NavModel::StateVector truth0;
  truth0 << position(0.0), q_true.toRotationMatrix().transpose() * velocity(0.0), bias_acc, e0, bias_gyro;
  filter.initialise(0, draw<15>(truth0, P0, rng, normal), P0);
  TumblingResult out;
  const int steps = static_cast<int>(duration_s / dt);
  for (int k = 1; k <= steps; ++k) {
    const double t = k * dt;
    // The rate of the step (held over it, as the filter holds the sample) and the specific force
    // at its mid-point attitude and time.
    const Eigen::Vector3d rate = options.constant_rate_rad_s.value_or(
        Eigen::Vector3d(amp.cwiseProduct((freq * t + phase).array().sin().matrix())));
    const Eigen::Matrix3d R_mid = (q_true * quaternion_from_vector(0.5 * dt * rate)).toRotationMatrix();
    const Eigen::Vector3d force = R_mid.transpose() * (acceleration(t - 0.5 * dt) - math::gravity_ned(kG));
    q_true = (q_true * quaternion_from_vector(rate * dt)).normalized();
    const Eigen::Vector3d gyro = rate + bias_gyro + draw3(psd.segment<3>(kNavNoiseGyro) / dt, rng, normal);
    const Eigen::Vector3d acc = force + bias_acc + draw3(psd.segment<3>(kNavNoiseAcc) / dt, rng, normal);
    bias_gyro += draw3(psd.segment<3>(kNavNoiseGyroWalk) * dt, rng, normal);
    bias_acc += draw3(psd.segment<3>(kNavNoiseAccWalk) * dt, rng, normal);
    filter.predict(static_cast<std::uint64_t>(k) * dt_us, gyro, acc);
    const Eigen::Matrix3d R = q_true.toRotationMatrix();
    const Eigen::Vector3d p = position(t);
    if (k % 2 == 0) filter.update_mag(R.transpose() * m_ned + draw3(tuning.mag_var, rng, normal));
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
    out.max_tilt_rad = std::max(out.max_tilt_rad, std::acos(std::clamp(R(2, 2), -1.0, 1.0)));
    const Eigen::Vector3d dtheta = vector_from_quaternion(q_true * filter.attitude().conjugate());
    if (t >= options.settle_s) out.max_attitude_error_rad = std::max(out.max_attitude_error_rad, dtheta.norm());
    if (k % check_every == 0) {
      const NavModel::StateVector& x = filter.state();
      NavModel::StateVector e;
      e << p - x.segment<3>(kNavX), velocity(t) - filter.velocity_ned(), bias_acc - x.segment<3>(kNavBiasAx), dtheta,
          bias_gyro - x.segment<3>(kNavBiasP);
      const NavModel::StateMatrix P = filter.error_covariance();
      out.nees.push_back(math::nees(e, P));
      out.errors.push_back(e);
      out.P.push_back(P);
    }
    out.final_position_error_m = (p - filter.state().segment<3>(kNavX)).norm();
    out.final_attitude_error_rad = dtheta.norm();
  }
  for (int s = 0; s < 6; ++s) {
    out.ir_accepted += filter.stats(static_cast<FullMeasurementKind>(ir_kind(s))).accepted;
    out.ir_ambiguous += filter.stats(static_cast<FullMeasurementKind>(ir_kind(s))).ambiguous;
  }
  return out;
}

/// The mean over every check of every run.
inline double grand_mean(const std::vector<std::vector<double>>& runs) {
  double s = 0.0;
  std::size_t n = 0;
  for (const auto& r : runs) {
    for (const double v : r) s += v;
    n += r.size();
  }
  return s / static_cast<double>(n);
}

/// How many check times have the average NEES over the runs inside `bounds`.
inline int checks_inside(const std::vector<std::vector<double>>& runs, const math::Interval& bounds) {
  int inside = 0;
  for (std::size_t c = 0; c < runs.front().size(); ++c) {
    double s = 0.0;
    for (const auto& r : runs) s += r[c];
    inside += bounds.contains(s / static_cast<double>(runs.size())) ? 1 : 0;
  }
  return inside;
}

/// `runs` tumbling flights of duration_s drawn one after the other from one generator seeded
/// `seed`: the NEES of every check, the 95 % interval of its average over the runs (15 dof) and
/// how many checks have the average inside, and the worst of what the tests assert.
struct TumblingMonteCarlo {
  std::vector<std::vector<double>> nees;
  math::Interval bounds{};
  int inside{0};
  double grand{0.0};
  int singular_runs{0};  // past |theta| = 85 deg
  double max_theta_rad{0.0};
  double worst_final_position_m{0.0};
  double worst_final_attitude_rad{0.0};
  std::uint64_t ir_accepted{0}, ir_ambiguous{0};
};

inline TumblingMonteCarlo tumbling_monte_carlo(const FullTuning& tuning, std::uint64_t seed, int runs,
                                               double duration_s, int check_every) {
  std::mt19937_64 rng(seed);
  TumblingMonteCarlo mc;
  for (int r = 0; r < runs; ++r) {
    const TumblingResult res = run_tumbling(tuning, rng, duration_s, check_every);
    mc.nees.push_back(res.nees);
    mc.singular_runs += res.max_abs_theta_rad > math::deg_to_rad(85.0) ? 1 : 0;
    mc.max_theta_rad = std::max(mc.max_theta_rad, res.max_abs_theta_rad);
    mc.worst_final_position_m = std::max(mc.worst_final_position_m, res.final_position_error_m);
    mc.worst_final_attitude_rad = std::max(mc.worst_final_attitude_rad, res.final_attitude_error_rad);
    mc.ir_accepted += res.ir_accepted;
    mc.ir_ambiguous += res.ir_ambiguous;
  }
  mc.bounds = math::chi2_average_interval(0.95, 15, runs);
  mc.inside = checks_inside(mc.nees, mc.bounds);
  mc.grand = grand_mean(mc.nees);
  return mc;
}

/// What both engines' Monte Carlo tests assert: the flights reach the singularity (a quarter of
/// the runs within 5 deg of it), the average NEES over the runs inside its 95 % interval at >= 85 %
/// of the checks and the grand mean within 15 % of 15, as the Euler filter's test
/// (filters_test.cpp); never diverging: at the end of every run within a few sigma of the ranges'
/// 5 cm and well under a degree.
inline void expect_tumbling_consistent(const TumblingMonteCarlo& mc) {
  EXPECT_GE(mc.singular_runs, static_cast<int>(mc.nees.size()) / 4);
  const std::size_t checks = mc.nees.front().size();
  EXPECT_GE(mc.inside, 0.85 * static_cast<double>(checks))
      << "ANEES inside [" << mc.bounds.lower << ", " << mc.bounds.upper << "] at " << mc.inside << " of " << checks;
  EXPECT_NEAR(mc.grand, 15.0, 0.15 * 15.0);
  EXPECT_LT(mc.worst_final_position_m, 0.1);
  EXPECT_LT(mc.worst_final_attitude_rad, math::deg_to_rad(2.0));
}

}  // namespace quadnav::estimation::test
