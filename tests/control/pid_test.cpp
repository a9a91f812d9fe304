#include "quadnav/control/pid.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace quadnav::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct StepResult {
  double final_error{0.0};
  double final_velocity{0.0};
  double overshoot{0.0};         // max of x - x_d past the target, >= 0
  double settling_time_s{0.0};   // last time |e| > band
  double max_abs_integral{0.0};
};

// Double integrator x_ddot = u + disturbance driven by the PID towards x_d, exact ZOH steps.
StepResult run_double_integrator(Pid& pid, double x_d, double disturbance, double duration_s,
                                 double band, double dt_s = 0.01) {
  double x = 0.0;
  double v = 0.0;
  StepResult r;
  const int steps = static_cast<int>(std::lround(duration_s / dt_s));
  for (int k = 0; k < steps; ++k) {
    const double u = pid.update(x - x_d, v, dt_s);
    const double a = u + disturbance;
    x += v * dt_s + 0.5 * a * dt_s * dt_s;
    v += a * dt_s;
    const double t = (k + 1) * dt_s;
    r.overshoot = std::max(r.overshoot, (x - x_d) * (x_d > 0.0 ? 1.0 : -1.0));
    if (std::abs(x - x_d) > band) r.settling_time_s = t;
    r.max_abs_integral = std::max(r.max_abs_integral, std::abs(pid.integral()));
  }
  r.final_error = x - x_d;
  r.final_velocity = v;
  return r;
}

TEST(Pid, SignFormGivesOutputAgainstTheError) {
  Pid pid({.kp = 2.0, .ki = 1.0, .kd = 0.5});
  // e = x - x_d > 0 with e_dot > 0: every term pushes u negative, (4-1) sign form.
  const double u = pid.update(0.3, 0.2, 0.01);
  EXPECT_DOUBLE_EQ(u, -2.0 * 0.3 - 1.0 * (0.3 * 0.01) - 0.5 * 0.2);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.3 * 0.01);
}

TEST(Pid, StepOnDoubleIntegratorSettlesAndIntegralRemovesSteadyError) {
  // s^3 + kd s^2 + kp s + ki is Hurwitz (kd kp > ki), so the loop settles.
  const PidParams with_i{.kp = 4.0, .ki = 2.0, .kd = 3.0};
  const double disturbance = -0.8;  // constant force the integrator must cancel
  Pid pid(with_i);
  const StepResult r = run_double_integrator(pid, 1.0, disturbance, 40.0, 0.02);
  EXPECT_LT(std::abs(r.final_error), 1e-4);
  EXPECT_LT(std::abs(r.final_velocity), 1e-4);
  EXPECT_LT(r.settling_time_s, 15.0);
  // At rest the integral term alone carries the disturbance: -ki I + d = 0.
  EXPECT_NEAR(pid.integral(), disturbance / with_i.ki, 1e-3);

  // Without Ki the same loop keeps the steady error e = d / kp.
  PidParams without_i = with_i;
  without_i.ki = 0.0;
  Pid pd(without_i);
  const StepResult r0 = run_double_integrator(pd, 1.0, disturbance, 40.0, 0.02);
  EXPECT_NEAR(r0.final_error, disturbance / with_i.kp, 1e-4);
  std::cout << "[figure] PID step, double integrator: settling(2%) " << r.settling_time_s
            << " s, overshoot " << r.overshoot << " m, steady error with Ki " << r.final_error
            << " m, without Ki " << r0.final_error << " m\n";
}

TEST(Pid, AntiWindupBoundsIntegralAndReducesOvershootAfterSaturation) {
  // A 20 m step with |u| <= 1: the output saturates for several seconds.
  PidParams aw{.kp = 1.0, .ki = 0.3, .kd = 2.5, .integral_limit = 1.0,
               .output_min = -1.0, .output_max = 1.0, .conditional_integration = true};
  PidParams none = aw;
  none.integral_limit = kInf;
  none.conditional_integration = false;
  PidParams clamp_only = none;
  clamp_only.integral_limit = 1.0;
  PidParams conditional_only = aw;
  conditional_only.integral_limit = kInf;

  PidParams pd_only = none;
  pd_only.ki = 0.0;
  Pid pid_aw(aw), pid_none(none), pid_clamp(clamp_only), pid_cond(conditional_only), pid_pd(pd_only);
  const StepResult r_pd = run_double_integrator(pid_pd, 20.0, 0.0, 60.0, 0.2);
  const StepResult r_aw = run_double_integrator(pid_aw, 20.0, 0.0, 60.0, 0.2);
  const StepResult r_none = run_double_integrator(pid_none, 20.0, 0.0, 60.0, 0.2);
  const StepResult r_clamp = run_double_integrator(pid_clamp, 20.0, 0.0, 60.0, 0.2);
  const StepResult r_cond = run_double_integrator(pid_cond, 20.0, 0.0, 60.0, 0.2);

  // Windup is real here: without protection the integral grows to many times the limit.
  EXPECT_GT(r_none.max_abs_integral, 10.0);
  EXPECT_LE(r_aw.max_abs_integral, aw.integral_limit);
  EXPECT_LT(r_cond.max_abs_integral, 0.1 * r_none.max_abs_integral);
  // Both mechanisms cut the overshoot; together at least by half.
  EXPECT_LT(r_aw.overshoot, 0.5 * r_none.overshoot);
  EXPECT_LT(r_clamp.overshoot, r_none.overshoot);
  EXPECT_LT(r_cond.overshoot, r_none.overshoot);
  // All settle in the end.
  EXPECT_LT(std::abs(r_aw.final_error), 1e-3);
  EXPECT_LT(r_aw.settling_time_s, r_none.settling_time_s);
  std::cout << "[figure] anti-windup, 20 m step, |u|<=1: overshoot PD only " << r_pd.overshoot
            << " m, PID none " << r_none.overshoot
            << " m, clamp " << r_clamp.overshoot << " m, conditional " << r_cond.overshoot
            << " m, both " << r_aw.overshoot << " m; max |I| none " << r_none.max_abs_integral
            << ", both " << r_aw.max_abs_integral << "; settling none " << r_none.settling_time_s
            << " s, both " << r_aw.settling_time_s << " s\n";
}

TEST(Pid, IntegralClampedToLimit) {
  Pid pid({.kp = 0.0, .ki = 1.0, .kd = 0.0, .integral_limit = 0.25});
  for (int k = 0; k < 100; ++k) pid.update(1.0, 0.0, 0.01);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.25);
  EXPECT_DOUBLE_EQ(pid.output(), -0.25);
  for (int k = 0; k < 100; ++k) pid.update(-1.0, 0.0, 0.01);
  EXPECT_DOUBLE_EQ(pid.integral(), -0.25);
}

TEST(Pid, ConditionalIntegrationStopsOnlyInTheSaturatedDirection) {
  Pid pid({.kp = 10.0, .ki = 1.0, .kd = 0.0, .output_min = -1.0, .output_max = 1.0});
  // e = -1: P term +10 saturates high; integrating e would push u higher: no integration.
  pid.update(-1.0, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.0);
  EXPECT_DOUBLE_EQ(pid.output(), 1.0);
  EXPECT_TRUE(pid.output_clipped());
  // Small positive error: not saturated, integrates.
  pid.update(0.05, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.005);
  EXPECT_FALSE(pid.output_clipped());

  // A downstream limit reported by the mixer acts the same way.
  Pid q({.kp = 0.1, .ki = 1.0, .kd = 0.0});
  q.update(-0.1, 0.0, 0.1, Saturation::kUpper);  // push = +0.1 > 0 while limited above
  EXPECT_DOUBLE_EQ(q.integral(), 0.0);
  q.update(0.1, 0.0, 0.1, Saturation::kUpper);  // push < 0: unwinds, allowed
  EXPECT_DOUBLE_EQ(q.integral(), 0.01);
  q.update(0.1, 0.0, 0.1, Saturation::kLower);  // push < 0 while limited below
  EXPECT_DOUBLE_EQ(q.integral(), 0.01);
  // Negative ki flips which error direction winds up.
  Pid n({.kp = 0.0, .ki = -1.0, .kd = 0.0});
  n.update(0.1, 0.0, 0.1, Saturation::kUpper);  // push = +0.1: held
  EXPECT_DOUBLE_EQ(n.integral(), 0.0);
}

TEST(Pid, OutputLimited) {
  Pid pid({.kp = 1.0, .ki = 0.0, .kd = 0.0, .output_min = -0.5, .output_max = 2.0});
  EXPECT_DOUBLE_EQ(pid.update(-5.0, 0.0, 0.01), 2.0);
  EXPECT_DOUBLE_EQ(pid.update(5.0, 0.0, 0.01), -0.5);
  EXPECT_DOUBLE_EQ(pid.update(0.1, 0.0, 0.01), -0.1);
}

TEST(Pid, ResetRestoresFreshBehaviourAndIsDeterministic) {
  const PidParams p{.kp = 1.3, .ki = 0.7, .kd = 0.2, .integral_limit = 3.0};
  Pid a(p), b(p);
  for (int k = 0; k < 50; ++k) a.update(std::sin(0.1 * k), std::cos(0.1 * k), 0.01);
  EXPECT_NE(a.integral(), 0.0);
  a.reset();
  EXPECT_EQ(a.integral(), 0.0);
  EXPECT_EQ(a.output(), 0.0);
  for (int k = 0; k < 50; ++k) {
    const double e = std::sin(0.3 * k);
    const double ua = a.update(e, 0.5 * e, 0.01);
    const double ub = b.update(e, 0.5 * e, 0.01);
    EXPECT_EQ(ua, ub);  // bit for bit
  }
}

TEST(Pid, RejectsBadParametersAndInputs) {
  EXPECT_THROW(Pid({.kp = kInf}), std::invalid_argument);
  EXPECT_THROW(Pid({.ki = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(Pid({.integral_limit = -1.0}), std::invalid_argument);
  EXPECT_THROW(Pid({.output_min = 1.0, .output_max = 0.0}), std::invalid_argument);
  try {
    validate(PidParams{.output_min = 1.0, .output_max = 0.0}, "controller.roll");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller.roll.output_min"), std::string::npos);
  }
  Pid pid;
  EXPECT_THROW(pid.update(0.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(pid.update(0.0, 0.0, -0.01), std::invalid_argument);
  EXPECT_THROW(pid.update(std::nan(""), 0.0, 0.01), std::invalid_argument);
  EXPECT_THROW(pid.update(0.0, kInf, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::control

namespace quadnav::control {
namespace {

TEST(Pid, IntegralBandIntegratesOnlySmallErrors) {
  PidParams p{.kp = 1.0, .ki = 1.0, .kd = 0.0};
  p.integral_band = 0.1;
  Pid pid(p);
  pid.update(0.5, 0.0, 0.01);  // outside the band: not integrated
  EXPECT_EQ(pid.integral(), 0.0);
  pid.update(0.05, 0.0, 0.01);  // inside: integrated
  EXPECT_NEAR(pid.integral(), 0.0005, 1e-15);
  pid.update(-0.1, 0.0, 0.01);  // on the edge: integrated
  EXPECT_NEAR(pid.integral(), -0.0005, 1e-15);
  p.integral_band = -1.0;
  EXPECT_THROW(Pid{p}, std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::control
