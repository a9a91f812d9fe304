// The AHRS's real-data options (AccelMotionConfig, MagDisturbanceConfig, RestDetectionConfig,
// MagHeadingMeasurement) on synthetic IMU data at BROAD's rate: each option against the thesis
// behaviour on the motion or disturbance it is made for.

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/measurements/mag_heading.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "test_support.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kDt = 0.0035;  // BROAD's 285.714 Hz
constexpr double kG = 9.806;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kFieldUt = 50.0;  // norm of the synthetic field [uT]

// A real-IMU tuning like configs/real-imu.yaml; every option off (callers switch them on).
AhrsTuning real_imu_tuning() {
  AhrsTuning t;
  t.q_sample_period_s = kDt;
  t.gyro_noise_var = Eigen::Vector3d::Constant(1e-5);
  t.gyro_bias_walk_var = Eigen::Vector3d::Constant(1e-10);
  t.acc_var = Eigen::Vector3d::Constant(0.01);
  t.initial_sigma_gyro_bias_rad_s = 0.005;
  t.ekf.integrator = Integrator::kRk4;
  return t;
}

AccelMotionConfig motion_on() {
  AccelMotionConfig a;
  a.enabled = true;
  a.norm_gain = 1.0;
  a.rate_gain_m_s2_per_rad_s = 0.3;
  a.reject_norm_m_s2 = 3.0;
  return a;
}

AhrsSetup inclined_setup() {
  AhrsSetup s;
  const double incl = 65.0 * kDeg;
  s.mag_reference_ned = Eigen::Vector3d(std::cos(incl), 0.0, std::sin(incl));
  s.mag_reference_norm = kFieldUt;
  return s;
}

struct Motion {
  std::function<Eigen::Vector3d(double)> rate_body;   // true body rate [rad/s]
  std::function<Eigen::Vector3d(double)> acc_ned;     // true acceleration [m/s^2]
  std::function<Eigen::Vector3d(double, const Eigen::Vector3d&)> mag_disturbance;  // added to the body field [uT]
  Eigen::Vector3d euler0{0.1, -0.05, 0.3};
  Eigen::Vector3d gyro_bias{0.0, 0.0, 0.0};
  double duration_s{20.0};
};

struct RunResult {
  double inclination_rms{0}, heading_rms{0};
  double inclination_max{0}, heading_max{0};
  Eigen::Vector3d bias_error{0, 0, 0};
  AhrsCounters counters{};
  MeasurementStats mag_stats{};
};

// Simulates the motion, feeds the filter (gyro held as the rate over the interval ending at the
// sample, as replay's gyro_hold: current) and scores it after `score_from_s`.
RunResult run(const Motion& m, const AhrsSetup& setup, const AhrsTuning& tuning, std::uint64_t seed,
              double score_from_s = 0.0, bool start_with_true_bias = false) {
  std::mt19937_64 rng(seed);
  math::NormalSampler normal;
  AhrsFilter filter(setup, tuning);
  const Eigen::Vector3d m_ned = setup.reference_ned() * kFieldUt;
  Eigen::Quaterniond q = math::quat_from_euler(m.euler0);
  AhrsFilter::State x0 = AhrsFilter::State::Zero();
  x0.segment<3>(kAhrsPhi) = m.euler0;
  if (start_with_true_bias) x0.segment<3>(kAhrsBiasP) = m.gyro_bias;
  AhrsFilter::Covariance P0 = AhrsFilter::Covariance::Zero();
  P0.diagonal() << 1e-4, 1e-4, 1e-4, 2.5e-5, 2.5e-5, 2.5e-5;
  filter.initialise(0, x0, P0);
  const double gyro_sigma = 0.0017, acc_sigma = 0.04, mag_sigma = 0.3;
  RunResult out;
  double si = 0, sh = 0;
  int n = 0;
  const int steps = static_cast<int>(m.duration_s / kDt);
  for (int k = 1; k <= steps; ++k) {
    const double t0 = (k - 1) * kDt, t = k * kDt;
    const Eigen::Vector3d w = m.rate_body(t0 + 0.5 * kDt);
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * kDt, w.norm() > 0 ? w.normalized()
                                                                               : Eigen::Vector3d::UnitX())))
            .normalized();
    const Eigen::Matrix3d R = q.toRotationMatrix();  // R_ned_body
    Eigen::Vector3d gyro = w + m.gyro_bias;
    for (int i = 0; i < 3; ++i) gyro(i) += gyro_sigma * normal(rng);
    Eigen::Vector3d acc = math::specific_force_body_from_ned(R, Eigen::Vector3d(m.acc_ned(t)), kG);  // (5-4)
    for (int i = 0; i < 3; ++i) acc(i) += acc_sigma * normal(rng);
    Eigen::Vector3d mag = R.transpose() * m_ned;
    if (m.mag_disturbance) mag += m.mag_disturbance(t, mag);
    for (int i = 0; i < 3; ++i) mag(i) += mag_sigma * normal(rng);
    const auto time_us = static_cast<std::uint64_t>(std::llround(t * 1e6));
    filter.predict(time_us, gyro);
    filter.update_accel(acc);
    filter.update_mag(mag);
    filter.update_rest(gyro, acc);
    if (t < score_from_s) continue;
    // The BROAD metric's split of the earth-frame error.
    const math::EarthAttitudeError e =
        math::attitude_error_earth(math::quat_from_euler(Eigen::Vector3d(filter.state().segment<3>(kAhrsPhi))), q);
    si += e.inclination_rad * e.inclination_rad;
    sh += e.heading_rad * e.heading_rad;
    out.inclination_max = std::max(out.inclination_max, e.inclination_rad);
    out.heading_max = std::max(out.heading_max, e.heading_rad);
    ++n;
  }
  out.inclination_rms = std::sqrt(si / n);
  out.heading_rms = std::sqrt(sh / n);
  out.bias_error = filter.state().segment<3>(kAhrsBiasP) - m.gyro_bias;
  out.counters = filter.counters();
  out.mag_stats = filter.stats(kAhrsMag);
  return out;
}

Eigen::Vector3d tumbling(double t) {
  return {0.8 * std::sin(1.3 * t), 0.6 * std::sin(0.9 * t + 1.0), 0.5 + 0.3 * std::cos(0.7 * t)};
}
Eigen::Vector3d bursts(double t) {
  // Every 2 s a horizontal move-and-stop: +6 m/s^2 for 0.25 s, then -6 m/s^2 for 0.25 s
  // (an apparent tilt of 31 deg to the static model), alternating between north and east.
  const double phase = std::fmod(t, 2.0);
  const double a = phase > 1.0 && phase < 1.25 ? 6.0 : (phase >= 1.25 && phase < 1.5 ? -6.0 : 0.0);
  return std::fmod(t, 4.0) < 2.0 ? Eigen::Vector3d(a, 0.0, 0.0) : Eigen::Vector3d(0.0, a, 0.0);
}
Eigen::Vector3d no_acc(double) { return Eigen::Vector3d::Zero(); }
Eigen::Vector3d still(double) { return Eigen::Vector3d::Zero(); }

TEST(AhrsRealData, MotionAdaptiveAccelerometerKeepsTiltThroughAccelerationBursts) {
  // Rotating, with short strong horizontal accelerations: the static model (6-27a..c) takes them
  // for tilt; the adaptive R sees ||f| - g| = 1.7 m/s^2 and down-weights those samples ~300x.
  Motion m;
  m.rate_body = tumbling;
  m.acc_ned = bursts;
  AhrsTuning fixed = real_imu_tuning();
  fixed.mag_disturbance.heading_only = true;  // isolate the accelerometer's effect on tilt
  AhrsTuning adaptive = fixed;
  adaptive.accel_motion = motion_on();
  const RunResult rf = run(m, inclined_setup(), fixed, 11, 1.0);
  const RunResult ra = run(m, inclined_setup(), adaptive, 11, 1.0);
  RecordProperty("inclination_max_static_deg", std::to_string(rf.inclination_max / kDeg));
  RecordProperty("inclination_max_adaptive_deg", std::to_string(ra.inclination_max / kDeg));
  EXPECT_GT(rf.inclination_max, 10.0 * kDeg);  // measured 21.6 deg
  EXPECT_LT(ra.inclination_max, 2.0 * kDeg);   // measured 1.0 deg
  EXPECT_LT(ra.inclination_rms, 0.5 * rf.inclination_rms);
  EXPECT_GT(ra.counters.acc_downweighted, 1000u);
  EXPECT_EQ(rf.counters.acc_downweighted, 0u);
}

TEST(AhrsRealData, AccelerometerSamplesFarFromGAreNotUsedAndCounted) {
  Motion m;
  m.rate_body = still;
  m.acc_ned = [](double t) { return Eigen::Vector3d(0.0, 0.0, t > 2.0 && t < 3.0 ? -8.0 : 0.0); };  // 1 s "drop"
  m.duration_s = 4.0;
  AhrsTuning t = real_imu_tuning();
  t.accel_motion = motion_on();
  const RunResult r = run(m, inclined_setup(), t, 12);
  // |f| = 1.8 m/s^2 for 1 s: ~286 samples beyond reject_norm_m_s2 = 3.
  EXPECT_GT(r.counters.acc_rejected_motion, 250u);
  EXPECT_LT(r.counters.acc_rejected_motion, 300u);
  EXPECT_LT(r.inclination_max, 1.0 * kDeg);
}

Eigen::Vector3d magnet_step(double t, const Eigen::Vector3d&) {
  // A magnet fixed to the body from 4 s to 14 s (hard iron: constant in the body frame).
  return (t > 4.0 && t < 14.0) ? Eigen::Vector3d(20.0, -35.0, 15.0) : Eigen::Vector3d::Zero();
}

TEST(AhrsRealData, MagnetStepWithHeadingOnlyAndNormDipChecksLeavesAttitudeUnaffected) {
  Motion m;
  m.rate_body = [](double t) { return Eigen::Vector3d(0.3 * std::sin(0.8 * t), 0.2 * std::cos(0.6 * t), 0.3); };
  m.acc_ned = no_acc;
  m.mag_disturbance = magnet_step;
  m.duration_s = 18.0;
  AhrsTuning thesis_mag = real_imu_tuning();  // 3-D field measurement, fully trusted (6-27d..f)
  AhrsTuning robust = thesis_mag;
  robust.mag_disturbance.heading_only = true;
  robust.mag_disturbance.heading_var_rad2 = std::pow(5.0 * kDeg, 2);
  robust.mag_disturbance.norm_tolerance = 0.1;
  robust.mag_disturbance.dip_tolerance_rad = 10.0 * kDeg;
  robust.mag_disturbance.recovery_s = 1.0;
  const RunResult rt = run(m, inclined_setup(), thesis_mag, 21, 1.0, true);
  const RunResult rr = run(m, inclined_setup(), robust, 21, 1.0, true);
  RecordProperty("thesis_mag_inclination_max_deg", std::to_string(rt.inclination_max / kDeg));
  RecordProperty("thesis_mag_heading_max_deg", std::to_string(rt.heading_max / kDeg));
  RecordProperty("robust_inclination_max_deg", std::to_string(rr.inclination_max / kDeg));
  RecordProperty("robust_heading_max_deg", std::to_string(rr.heading_max / kDeg));
  EXPECT_GT(rt.inclination_max, 5.0 * kDeg);
  EXPECT_GT(rt.heading_max, 10.0 * kDeg);
  EXPECT_LT(rr.inclination_max, 0.5 * kDeg);
  EXPECT_LT(rr.heading_max, 2.0 * kDeg);
  // 10 s of disturbance at 285.7 Hz, plus the 1 s recovery.
  EXPECT_GT(rr.counters.mag_rejected_norm + rr.counters.mag_rejected_dip, 2700u);
  EXPECT_GT(rr.counters.mag_rejected_recovery, 250u);
  EXPECT_EQ(rr.mag_stats.last_dof, 1);
}

TEST(AhrsRealData, HeadingOnlyUpdateCannotTiltRollPitch) {
  // The same magnet without any rejection: the heading-only update turns the heading to the
  // disturbed field, but roll/pitch stay with the accelerometer; the 3-D update tilts them.
  Motion m;
  m.rate_body = still;
  m.acc_ned = no_acc;
  m.mag_disturbance = magnet_step;
  m.duration_s = 10.0;
  AhrsTuning three_d = real_imu_tuning();
  AhrsTuning heading = three_d;
  heading.mag_disturbance.heading_only = true;
  const RunResult r3 = run(m, inclined_setup(), three_d, 31, 1.0, true);
  const RunResult rh = run(m, inclined_setup(), heading, 31, 1.0, true);
  RecordProperty("three_d_inclination_max_deg", std::to_string(r3.inclination_max / kDeg));
  RecordProperty("heading_only_inclination_max_deg", std::to_string(rh.inclination_max / kDeg));
  EXPECT_GT(rh.heading_max, 10.0 * kDeg);  // the disturbance did reach the heading
  EXPECT_LT(rh.inclination_max, 0.2 * kDeg);
  EXPECT_GT(r3.inclination_max, 2.0 * kDeg);
}

TEST(AhrsRealData, DipCheckCatchesAFieldRotatedAtTheSameNorm) {
  Motion m;
  m.rate_body = [](double) { return Eigen::Vector3d(0.0, 0.0, 0.2); };
  m.acc_ned = no_acc;
  m.duration_s = 10.0;
  // From 3 s to 7 s the body field is rotated 30 deg about the body x axis: its norm is unchanged.
  m.mag_disturbance = [](double t, const Eigen::Vector3d& b) -> Eigen::Vector3d {
    if (!(t > 3.0 && t < 7.0)) return Eigen::Vector3d::Zero();
    return Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d::UnitX()) * b - b;
  };
  AhrsTuning t = real_imu_tuning();
  t.mag_disturbance.heading_only = true;
  t.mag_disturbance.heading_var_rad2 = std::pow(5.0 * kDeg, 2);
  t.mag_disturbance.norm_tolerance = 0.1;
  t.mag_disturbance.dip_tolerance_rad = 10.0 * kDeg;
  const RunResult r = run(m, inclined_setup(), t, 41, 0.0, true);
  EXPECT_EQ(r.counters.mag_rejected_norm, 0u);
  EXPECT_GT(r.counters.mag_rejected_dip, 1000u);
  EXPECT_LT(r.heading_max, 2.0 * kDeg);
  AhrsTuning no_dip = t;
  no_dip.mag_disturbance.dip_tolerance_rad = std::numeric_limits<double>::infinity();
  const RunResult rn = run(m, inclined_setup(), no_dip, 41, 0.0, true);
  EXPECT_GT(rn.heading_max, 10.0 * kDeg);  // without the dip check the rotated field turns the heading
}

TEST(AhrsRealData, RestDetectionMakesTheGyroBiasConvergeInAStillPhase) {
  // Still and tilted, with the magnet attached all the time: every mag sample fails the norm
  // check, so without rest detection nothing observes the yaw-rate bias.
  Motion m;
  m.rate_body = still;
  m.acc_ned = no_acc;
  m.mag_disturbance = [](double, const Eigen::Vector3d&) { return Eigen::Vector3d(20.0, -35.0, 15.0); };
  m.euler0 = {0.4, -0.3, 1.0};  // tilted at rest
  m.gyro_bias = {0.01, -0.02, 0.015};
  m.duration_s = 5.0;
  AhrsTuning off = real_imu_tuning();
  off.mag_disturbance.heading_only = true;
  off.mag_disturbance.norm_tolerance = 0.1;
  AhrsTuning on = off;
  on.rest.enabled = true;
  on.rest.gyro_threshold_rad_s = 0.05;  // above |bias| = 0.027 rad/s: rest is seen before the bias is known
  on.rest.rate_var = Eigen::Vector3d::Constant(1e-5);
  const RunResult r_off = run(m, inclined_setup(), off, 51);
  const RunResult r_on = run(m, inclined_setup(), on, 51);
  RecordProperty("bias_error_rest_rad_s", std::to_string(r_on.bias_error.norm()));
  RecordProperty("bias_error_no_rest_rad_s", std::to_string(r_off.bias_error.norm()));
  EXPECT_LT(r_on.bias_error.cwiseAbs().maxCoeff(), 3e-4);
  EXPECT_GT(r_off.bias_error.norm(), 5e-3);  // only the tilt makes part of the yaw-rate bias visible
  EXPECT_GT(r_on.counters.mag_rejected_norm, 1400u);
  // Rest is applied after min_duration_s = 0.5 s: (5 - 0.5) s of samples.
  EXPECT_NEAR(static_cast<double>(r_on.counters.rest_samples), 4.5 / kDt, 3.0);
  EXPECT_EQ(r_off.counters.rest_samples, 0u);
}

TEST(AhrsRealData, RestIsNotDetectedWhileRotating) {
  Motion m;
  m.rate_body = [](double) { return Eigen::Vector3d(0.0, 0.0, 0.1); };
  m.acc_ned = no_acc;
  m.duration_s = 3.0;
  AhrsTuning t = real_imu_tuning();
  t.rest.enabled = true;
  t.rest.gyro_threshold_rad_s = 0.05;
  const RunResult r = run(m, inclined_setup(), t, 52);
  EXPECT_EQ(r.counters.rest_samples, 0u);
}

TEST(AhrsRealData, HeadingMeasurementIsZeroAtTheTruthAndWrapsItsInnovation) {
  std::mt19937_64 rng(61);
  const Eigen::Vector3d m_ned = inclined_setup().reference_ned();
  const double ref_heading = std::atan2(m_ned.y(), m_ned.x());
  for (int n = 0; n < 200; ++n) {
    AhrsModel::StateVector x = test::random_ahrs_state(rng);
    const Eigen::Matrix3d R = math::dcm_from_euler(x(kAhrsPhi), x(kAhrsTheta), x(kAhrsPsi));
    const Eigen::Vector3d body = R.transpose() * m_ned * kFieldUt;
    const MagHeadingMeasurement<6, kAhrsPhi> meas(body, ref_heading, 1.0, kAhrsMag);
    Eigen::Matrix<double, 1, 1> h;
    Eigen::Matrix<double, 1, 6> H;
    ASSERT_TRUE(meas.evaluate(x, h, H));
    EXPECT_NEAR(h(0), ref_heading, 1e-9);
    // The dip of the levelled field is the reference's.
    const LevelledField l(body, x(kAhrsPhi), x(kAhrsTheta));
    EXPECT_NEAR(l.dip(), 65.0 * kDeg, 1e-9);
    // A yaw error of d gives the innovation -d, wrapped, also across +-pi.
    const double d = test::uniform(rng, -3.0, 3.0);
    AhrsModel::StateVector xe = x;
    xe(kAhrsPsi) = math::wrap_pi(x(kAhrsPsi) + d);
    ASSERT_TRUE(meas.evaluate(xe, h, H));
    EXPECT_NEAR(meas.z()(0) - h(0), -d, 1e-9);
  }
  // A vertical field has no heading.
  const MagHeadingMeasurement<6, kAhrsPhi> vertical(Eigen::Vector3d(0, 0, 40), 0.0, 1.0, kAhrsMag);
  Eigen::Matrix<double, 1, 1> h;
  Eigen::Matrix<double, 1, 6> H;
  EXPECT_FALSE(vertical.evaluate(AhrsModel::StateVector::Zero(), h, H));
}

TEST(AhrsRealData, InvalidMagSamplesAreCountedByTheHeadingUpdate) {
  AhrsTuning t = real_imu_tuning();
  t.mag_disturbance.heading_only = true;
  t.mag_disturbance.norm_tolerance = 0.1;
  AhrsFilter f(inclined_setup(), t);
  f.initialise(0, AhrsFilter::State::Zero(), AhrsFilter::Covariance::Identity() * 1e-4);
  const AhrsFilter::State before = f.state();
  EXPECT_EQ(f.update_mag(Eigen::Vector3d::Zero()).status, UpdateStatus::kInvalid);
  EXPECT_EQ(f.update_mag(Eigen::Vector3d(std::nan(""), 1.0, 1.0)).status, UpdateStatus::kInvalid);
  EXPECT_EQ(f.update_mag(Eigen::Vector3d(0.0, 0.0, kFieldUt)).status, UpdateStatus::kInvalid);  // vertical
  EXPECT_EQ(f.stats(kAhrsMag).invalid, 3u);
  EXPECT_EQ(f.stats(kAhrsMag).accepted, 0u);
  EXPECT_EQ(f.state(), before);
}

TEST(AhrsRealData, OptionsAreValidated) {
  AhrsTuning t = real_imu_tuning();
  t.mag_disturbance.norm_tolerance = 0.1;
  AhrsSetup no_norm = inclined_setup();
  no_norm.mag_reference_norm.reset();
  EXPECT_THROW(AhrsFilter(no_norm, t), std::invalid_argument);
  EXPECT_NO_THROW(AhrsFilter(inclined_setup(), t));
  AhrsTuning bad = real_imu_tuning();
  bad.accel_motion.norm_gain = -1.0;
  EXPECT_THROW(AhrsFilter(inclined_setup(), bad), std::invalid_argument);
  bad = real_imu_tuning();
  bad.rest.rate_var(1) = 0.0;
  EXPECT_THROW(AhrsFilter(inclined_setup(), bad), std::invalid_argument);
  bad = real_imu_tuning();
  bad.mag_disturbance.heading_var_rad2 = 0.0;
  EXPECT_THROW(AhrsFilter(inclined_setup(), bad), std::invalid_argument);
}

TEST(AhrsRealData, InitialiseFromSamplesTakesTheGivenGyroBias) {
  AhrsFilter f(inclined_setup(), real_imu_tuning());
  const Eigen::Vector3d m_ned = inclined_setup().reference_ned();
  f.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), m_ned, 100, Eigen::Vector3d(0.01, -0.02, 0.003));
  EXPECT_EQ(f.state()(kAhrsBiasP), 0.01);
  EXPECT_EQ(f.state()(kAhrsBiasQ), -0.02);
  EXPECT_EQ(f.state()(kAhrsBiasR), 0.003);
  AhrsFilter g(inclined_setup(), real_imu_tuning());
  g.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), m_ned, 100);
  EXPECT_EQ(g.state().segment<3>(kAhrsBiasP), Eigen::Vector3d::Zero());
  EXPECT_THROW(g.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), m_ned, 100,
                                         Eigen::Vector3d(std::nan(""), 0, 0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::estimation
