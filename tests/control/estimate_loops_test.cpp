// The loops designed for flying on an estimate (EstimateLoops, docs/control.md "Flying on the
// estimate"): the velocity observer, the feed-forwards, and the design's poles.

#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "quadnav/control/controller.hpp"
#include "quadnav/control/velocity_observer.hpp"
#include "quadnav/math/rotation.hpp"
#include "numerics.hpp"
#include "test_plant.hpp"

namespace quadnav::control {
namespace {

using math::deg_to_rad;

constexpr double kDt = 0.01;  // App. A-1
constexpr double kMass = 0.53;
constexpr double kG = 9.806;

// ---- the observer -------------------------------------------------------------------------------

TEST(VelocityObserver, GainsPutATriplePoleAtExpMinusBandwidthDt) {
  for (const double dt : {0.01, 0.002}) {
    for (const double w : {1.0, 6.0, 30.0}) {
      const Eigen::Vector3d l = velocity_observer_gains(w, dt);
      Eigen::Matrix3d A;
      A << 1, dt, 0.5 * dt * dt, 0, 1, dt, 0, 0, 1;
      const Eigen::Matrix3d M = A * (Eigen::Matrix3d::Identity() - l * Eigen::RowVector3d(1, 0, 0));
      // The characteristic polynomial's coefficients (a triple eigenvalue is ill-conditioned
      // numerically, its coefficients are not): z^3 - tr z^2 + c2 z - det = (z - z_o)^3.
      const double zo = std::exp(-w * dt);
      const double tr = M.trace();
      const double c2 = 0.5 * (tr * tr - (M * M).trace());
      EXPECT_NEAR(tr, 3.0 * zo, 1e-12) << w << " " << dt;
      EXPECT_NEAR(c2, 3.0 * zo * zo, 1e-12) << w << " " << dt;
      EXPECT_NEAR(M.determinant(), zo * zo * zo, 1e-12) << w << " " << dt;
    }
  }
  // For w dt << 1 they are dt times the continuous gains 3w, 3w^2, w^3 of (s + w)^3.
  const double dt = 1e-4, w = 2.0;
  const Eigen::Vector3d l = velocity_observer_gains(w, dt);
  EXPECT_NEAR(l(0) / dt / (3.0 * w), 1.0, 2.0 * w * dt);  // relative error O(w dt)
  EXPECT_NEAR(l(1) / dt / (3.0 * w * w), 1.0, 2.0 * w * dt);
  EXPECT_NEAR(l(2) / dt / (w * w * w), 1.0, 2.0 * w * dt);
}

// A point mass under the observer's own thrust model plus a constant acceleration the model does
// not know (what a tilt error of the estimate does): the observer finds the acceleration and the
// velocity.
TEST(VelocityObserver, FindsAnUnmodelledConstantAccelerationAndTheVelocity) {
  VelocityObserver obs({.bandwidth_rad_s = 6.0}, kMass, kG);
  const Eigen::Vector3d d_true(0.26, -0.17, 0.4);  // 1.5 deg and 1 deg of tilt error, a thrust deficit
  const Eigen::Vector3d euler(deg_to_rad(3.0), deg_to_rad(-2.0), deg_to_rad(30.0));
  const double thrust = kMass * kG * 1.01;
  const Eigen::Vector3d axis = math::dcm_from_euler(euler).col(2);
  Eigen::Vector3d a_true = -(thrust / kMass) * axis + d_true;
  a_true(2) += kG;
  Eigen::Vector3d p(1.0, 2.0, -1.5), v(0.1, 0.0, -0.05);
  for (int k = 0; k < 400; ++k) {  // 4 s
    obs.update(p, k == 0 ? Eigen::Vector3d::Zero() : v, kDt);  // starts with a wrong velocity
    obs.set_thrust(thrust, euler);
    p += v * kDt + 0.5 * a_true * kDt * kDt;
    v += a_true * kDt;
  }
  obs.update(p, Eigen::Vector3d::Zero(), kDt);
  EXPECT_LT((obs.disturbance_ned_m_s2() - d_true).norm(), 1e-6);
  EXPECT_LT((obs.velocity_ned_m_s() - v).norm(), 1e-7);
  EXPECT_LT((obs.position_ned_m() - p).norm(), 1e-8);
}

TEST(VelocityObserver, FirstUpdateAndResetStartFromTheMeasurement) {
  VelocityObserver obs({.bandwidth_rad_s = 4.0}, kMass, kG);
  EXPECT_TRUE(obs.enabled());
  const Eigen::Vector3d v0(0.3, -0.2, 0.1);
  EXPECT_EQ(obs.update({1, 1, -1}, v0, kDt), v0);
  obs.set_thrust(6.0, Eigen::Vector3d::Zero());
  obs.update({1.2, 1, -1}, v0, kDt);
  EXPECT_NE(obs.velocity_ned_m_s(), v0);
  obs.reset();
  const Eigen::Vector3d v1(-0.1, 0.0, 0.0);
  EXPECT_EQ(obs.update({2, 2, -2}, v1, kDt), v1);
  EXPECT_EQ(obs.disturbance_ned_m_s2(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(VelocityObserver({}, kMass, kG).enabled());
}

TEST(VelocityObserver, RejectsABadBandwidth) {
  for (const double w : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    try {
      validate(VelocityObserverParams{.bandwidth_rad_s = w}, "controller.on_estimate.velocity_observer");
      FAIL() << w;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("controller.on_estimate.velocity_observer.bandwidth_rad_s"),
                std::string::npos)
          << e.what();
    }
  }
  ControllerParams p;
  p.velocity_observer.bandwidth_rad_s = -2.0;
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);
}

// ---- the loops in the controller ----------------------------------------------------------------

TEST(EstimateLoops, WithLoopsKeepsTheVehicleAndLimitsOfTheBase) {
  ControllerParams base;
  base.mass_kg = 0.6;
  base.tilt_limit_rad = deg_to_rad(15.0);
  base.mixer.rotor_speed_max_rad_s = 380.0;
  const EstimateLoops loops;
  const ControllerParams c = with_loops(base, loops);
  EXPECT_EQ(c.mass_kg, 0.6);
  EXPECT_EQ(c.mixer.rotor_speed_max_rad_s, 380.0);
  EXPECT_EQ(c.x.kp, loops.x.kp);
  EXPECT_EQ(c.roll.kd, loops.roll.kd);
  EXPECT_EQ(c.x.output_max, deg_to_rad(15.0));
  EXPECT_EQ(c.y.output_min, -deg_to_rad(15.0));
  EXPECT_EQ(c.velocity_observer.bandwidth_rad_s, 6.0);
  EXPECT_TRUE(c.acceleration_feedforward);
  EXPECT_TRUE(c.disturbance_feedforward);
  // The thesis controller keeps them off.
  EXPECT_EQ(ControllerParams{}.velocity_observer.bandwidth_rad_s, 0.0);
  EXPECT_FALSE(ControllerParams{}.acceleration_feedforward);
  EXPECT_FALSE(ControllerParams{}.disturbance_feedforward);
}

TEST(EstimateLoops, AccelerationFeedForwardInvertsTheSmallAngleMaps) {
  ControllerParams p = with_loops({}, EstimateLoops{});
  p.disturbance_feedforward = false;
  CascadedController c(p);
  Reference ref = hold_reference({1.0, 1.0, -1.0}, 0.0);
  ref.acceleration_ned_m_s2 = {0.5, -0.3, 0.2};
  NavState s;
  s.position_ned_m = ref.position_ned_m;
  const ControllerOutput out = c.update(s, ref, kDt);
  // a_n = -g U_x, a_e = g U_y (4-5...4-8 corrected); z_dd = -r1 / m (4-9, 4-10).
  EXPECT_NEAR(out.u_x, -0.5 / kG, 1e-15);
  EXPECT_NEAR(out.u_y, -0.3 / kG, 1e-15);
  EXPECT_NEAR(out.theta_d, -0.5 / kG, 1e-15);  // nose down: accelerate north
  EXPECT_NEAR(out.phi_d, -0.3 / kG, 1e-15);    // left wing down: accelerate west
  EXPECT_NEAR(out.r1_N, -kMass * 0.2, 1e-12);
  Reference nan_ref = ref;
  nan_ref.acceleration_ned_m_s2(1) = std::nan("");
  EXPECT_THROW(c.update(s, nan_ref, kDt), std::invalid_argument);
  // Off (Table 4-1): the acceleration is not read at all.
  CascadedController t41;
  EXPECT_EQ(t41.update(s, nan_ref, kDt).u_x, 0.0);
}

TEST(EstimateLoops, ResetRestartsTheObserverBitForBit) {
  const ControllerParams p = with_loops({}, EstimateLoops{});
  CascadedController a(p), b(p);
  const Reference ref = hold_reference({0, 0, -1.0}, 0.5);
  NavState s;
  s.position_ned_m = {0.3, -0.2, -0.8};
  s.euler_rad = {0.05, -0.04, 0.1};
  for (int k = 0; k < 200; ++k) a.update(s, ref, kDt);
  EXPECT_NE(a.velocity_observer().disturbance_ned_m_s2(), Eigen::Vector3d::Zero());
  a.reset();
  for (int k = 0; k < 20; ++k) {
    s.position_ned_m(0) += 0.01;
    const ControllerOutput oa = a.update(s, ref, kDt), ob = b.update(s, ref, kDt);
    ASSERT_EQ(oa.rotor_speed_cmd_rad_s, ob.rotor_speed_cmd_rad_s) << k;
  }
}

// The case behind the design: the estimate's attitude is off by a constant tilt. The attitude loop
// holds the estimate at the command, so the true thrust is tilted by -delta and pushes the vehicle
// with g delta. Table 4-1's x loop (no Ki) leaves delta / Kp; the observer's disturbance estimate,
// cancelled, removes it.
struct TiltBiasRun {
  double final_error_m;
  double max_error_m;
};

TiltBiasRun hover_with_tilt_bias(const ControllerParams& cp, double bias_rad, double duration_s) {
  CascadedController controller(cp);
  testing::Plant plant;
  const Eigen::Vector3d target(1.0, 1.0, -1.5);
  NavState start;
  start.position_ned_m = target;
  plant.set_state(start);
  const Reference ref = hold_reference(target, 0.0);
  double max_err = 0.0;
  const int steps = static_cast<int>(std::lround(duration_s / kDt));
  for (int k = 0; k < steps; ++k) {
    NavState est = plant.nav_state();
    est.euler_rad(math::kTheta) += bias_rad;  // the estimate's pitch reads high
    const ControllerOutput out = controller.update(est, ref, kDt);
    for (int j = 0; j < 10; ++j) plant.step(out.U_achieved, kDt / 10);
    max_err = std::max(max_err, (plant.nav_state().position_ned_m - target).norm());
  }
  return {(plant.nav_state().position_ned_m - target).norm(), max_err};
}

TEST(EstimateLoops, ATiltErrorOfTheEstimateIsCancelledNotLeftAsDeltaOverKp) {
  const double bias = deg_to_rad(1.5);
  const TiltBiasRun t41 = hover_with_tilt_bias(testing::table41_without_bands(), bias, 60.0);
  const TiltBiasRun est = hover_with_tilt_bias(with_loops({}, EstimateLoops{}), bias, 60.0);
  const double expected_t41 = bias / 0.09;  // U_x = Kp e must hold the tilt: e = delta / Kp
  std::printf("figure: constant 1.5 deg tilt error of the estimate, hover: Table 4-1 loops settle %.3f m off "
              "(delta/Kp = %.3f m), the estimate loops %.5f m (max %.3f m on the way)\n",
              t41.final_error_m, expected_t41, est.final_error_m, est.max_error_m);
  EXPECT_NEAR(t41.final_error_m, expected_t41, 0.02 * expected_t41);
  EXPECT_LT(est.final_error_m, 1e-3);
  EXPECT_LT(est.max_error_m, 0.05);
}

// The design's numbers (docs/control.md, "The design"): the x/y PD with an ideal inner loop is a
// double pole at -2 rad/s; the observer is three times faster.
TEST(EstimateLoops, PositionLoopIsACriticallyDampedDoublePoleAtTwoRadPerSecond) {
  const EstimateLoops l;
  // s^2 + g Kd s + g Kp with a_n = -g U_x and U_x = -kp e - kd e_dot (kp, kd < 0 for x).
  const double a1 = -kG * l.x.kd, a0 = -kG * l.x.kp;
  EXPECT_NEAR(a1, 4.0, 0.01);
  EXPECT_NEAR(a0, 4.0, 0.01);
  EXPECT_NEAR(a1 * a1 - 4.0 * a0, 0.0, 0.05);  // double root at -a1 / 2
  EXPECT_EQ(l.y.kp, -l.x.kp);
  EXPECT_EQ(l.y.kd, -l.x.kd);
  EXPECT_EQ(l.x.ki, 0.0);
  EXPECT_NEAR(l.velocity_observer.bandwidth_rad_s, 3.0 * std::sqrt(a0), 0.01);
}

// Roll/pitch loop: plant J' s (s + c)(tau s + 1) theta = U, J' = I / (l k) with the rotor-speed
// lag tau = 0.085 s (docs/model.md) and, for the complete model, the rotor damping c = 10.6 1/s
// and effectiveness k = 0.946 identified on the default flight flown on the estimate with the
// Table 4-1 loops (tools/flyon_analysis.py plant); the simplified model has c = 0, k = 1. Closed loop with the PID on the error:
//   J' tau s^4 + J'(1 + c tau) s^3 + (J' c + Kd) s^2 + Kp s + Ki.
struct InnerLoop {
  double min_damping;
  double slowest_fast_pole;      // smallest |s| among poles faster than 1 rad/s
  double phase_lag_deg_at_2;     // of theta / theta_d at 2 rad/s
};

InnerLoop inner_loop(const PidParams& pid, double c, double k) {
  const double J = 6.228e-3 / 0.232 / k, tau = 0.085;
  const double a[5] = {J * tau, J * (1.0 + c * tau), J * c + pid.kd, pid.kp, pid.ki};
  Eigen::Matrix4d companion = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 4; ++i) companion(0, i) = -a[i + 1] / a[0];
  for (int i = 1; i < 4; ++i) companion(i, i - 1) = 1.0;
  const Eigen::VectorXcd poles = quadnav::test::eigenvalues(companion);
  InnerLoop r{1.0, std::numeric_limits<double>::infinity(), 0.0};
  for (int i = 0; i < 4; ++i) {
    const std::complex<double> p = poles(i);
    r.min_damping = std::min(r.min_damping, -p.real() / std::abs(p));
    if (std::abs(p) > 1.0) r.slowest_fast_pole = std::min(r.slowest_fast_pole, std::abs(p));
  }
  const std::complex<double> s(0.0, 2.0);
  const std::complex<double> T = (pid.kd * s * s + pid.kp * s + pid.ki) /
                                 ((((a[0] * s + a[1]) * s + a[2]) * s + a[3]) * s + a[4]);
  r.phase_lag_deg_at_2 = -std::arg(T) * 180.0 / 3.14159265358979323846;
  return r;
}

TEST(EstimateLoops, InnerLoopLagsLessAtThePositionBandwidthAndStaysDampedWithoutRotorDamping) {
  const PidParams t41 = ControllerParams{}.pitch, est = EstimateLoops{}.pitch;
  const InnerLoop t41_c = inner_loop(t41, 10.6, 0.946), est_c = inner_loop(est, 10.6, 0.946);
  const InnerLoop t41_s = inner_loop(t41, 0.0, 1.0), est_s = inner_loop(est, 0.0, 1.0);
  std::printf("figure: pitch loop, complete model: phase lag at 2 rad/s %.1f deg (Table 4-1) -> %.1f deg; "
              "slowest pole above 1 rad/s %.2f -> %.2f 1/s; least damping %.2f -> %.2f | simplified model: least "
              "damping %.2f -> %.2f\n",
              t41_c.phase_lag_deg_at_2, est_c.phase_lag_deg_at_2, t41_c.slowest_fast_pole, est_c.slowest_fast_pole,
              t41_c.min_damping, est_c.min_damping, t41_s.min_damping, est_s.min_damping);
  EXPECT_GT(t41_c.phase_lag_deg_at_2, 34.0);
  EXPECT_LT(est_c.phase_lag_deg_at_2, 25.0);
  EXPECT_GT(est_c.min_damping, 0.6);
  EXPECT_GT(est_s.min_damping, 0.3);  // Table 4-1's 0.31, kept for the model without rotor damping
}

}  // namespace
}  // namespace quadnav::control
