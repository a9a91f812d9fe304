// The onboard position control (4-5...4-10, position_control.hpp) and the navigation task's
// handover with the slot (navigator.hpp), against their formulas in double.
#include <gtest/gtest.h>

#include <cmath>

#include "quadnav/onboard/navigator.hpp"
#include "quadnav/onboard/position_control.hpp"

namespace quadnav::onboard {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Level at (1, 2, -1.5), at rest, heading psi.
NavState at_rest(double psi_rad) {
  NavState s;
  s.x.p[0] = 1.0f;
  s.x.p[1] = 2.0f;
  s.x.p[2] = -1.5f;
  s.x.q[0] = static_cast<float>(std::cos(psi_rad / 2.0));
  s.x.q[3] = static_cast<float>(std::sin(psi_rad / 2.0));
  nav_rotation_from_quaternion(s.x.q, s.R);
  return s;
}

PositionReference hold(const NavState& s) {
  PositionReference r;
  for (int k = 0; k < 3; ++k) r.p[k] = s.x.p[k];
  r.valid = true;
  return r;
}

PositionControlParams no_integrator() {
  PositionControlParams p;
  p.horizontal.ki = 0.0f;
  p.vertical.ki = 0.0f;
  return p;
}

TEST(PositionControl, DefaultsAreValidAndBadOnesAreRefused) {
  EXPECT_EQ(position_control_params_ok(PositionControlParams{}), 1);
  PositionControlParams p;
  p.hover_pwm = 300.0f;  // outside [0, 255]
  EXPECT_EQ(position_control_params_ok(p), 0);
  p = PositionControlParams{};
  p.horizontal.kd = -1.0f;
  EXPECT_EQ(position_control_params_ok(p), 0);
  p = PositionControlParams{};
  p.climb_accel_limit_m_s2 = 10.0f;  // >= g: the thrust ratio could reach 0
  EXPECT_EQ(position_control_params_ok(p), 0);
  p = PositionControlParams{};
  p.tilt_limit_rad = 0.0f;
  EXPECT_EQ(position_control_params_ok(p), 0);
}

TEST(PositionControl, OnTheReferenceAtRestItHoversLevel) {
  const PositionControlParams p;
  PositionControlState st;
  const NavState s = at_rest(0.3);
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, hold(s), 0.1f, 0, 0, c);
  ASSERT_TRUE(c.valid);
  EXPECT_EQ(c.roll_setpoint_units, 0);
  EXPECT_EQ(c.pitch_setpoint_units, 0);
  EXPECT_EQ(c.throttle_pwm, static_cast<int16_t>(std::lround(p.hover_pwm)));
  EXPECT_FALSE(c.tilt_limited);
}

TEST(PositionControl, NoReferenceNoCommand) {
  PositionControlState st;
  const NavState s = at_rest(0.0);
  PositionCommand c;
  c.valid = true;
  position_control_step(PositionControlParams{}, st, s.x, s.R, PositionReference{}, 0.1f, 100, 100, c);
  EXPECT_FALSE(c.valid);
}

// (4-5)...(4-8) with the small-angle map: 0.1 m north of the reference with heading psi asks for
// a_n = -kp 0.1, i.e. theta_d = -cos(psi) a_n / g and phi_d = -sin(psi) a_n / g ((4-7), (4-8) as
// corrected in docs/control.md: facing east, braking southwards is a roll to the right).
TEST(PositionControl, HorizontalErrorTiltsAgainstItInTheHeadingsFrame) {
  const PositionControlParams p = no_integrator();
  for (double psi_deg : {0.0, 30.0, 90.0, -135.0}) {
    SCOPED_TRACE(psi_deg);
    const double psi = psi_deg * kPi / 180.0;
    PositionControlState st;
    const NavState s = at_rest(psi);
    PositionReference r = hold(s);
    r.p[0] -= 0.1f;  // the vehicle is 0.1 m north of where it should be
    PositionCommand c;
    position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
    const double a_n = -static_cast<double>(p.horizontal.kp) * 0.1;
    EXPECT_NEAR(c.accel_ned[0], a_n, 1e-6);
    EXPECT_NEAR(c.accel_ned[1], 0.0, 1e-6);
    const double g = static_cast<double>(p.gravity_m_s2);
    EXPECT_NEAR(c.theta_d_rad, -std::cos(psi) * a_n / g, 1e-6);
    EXPECT_NEAR(c.phi_d_rad, -std::sin(psi) * a_n / g, 1e-6);
    EXPECT_NEAR(c.pitch_setpoint_units, c.theta_d_rad * p.pitch_units_per_rad, 0.5001);
    EXPECT_NEAR(c.roll_setpoint_units, c.phi_d_rad * p.roll_units_per_rad, 0.5001);
    // North error, heading north: nose up (theta_d > 0) to brake southwards (FRD).
    if (psi_deg == 0.0) {
      EXPECT_GT(c.pitch_setpoint_units, 0);
    }
  }
}

TEST(PositionControl, VelocityErrorAndLeadAndFeedforward) {
  const PositionControlParams p = no_integrator();
  PositionControlState st;
  NavState s = at_rest(0.0);
  s.x.v[1] = 0.2f;  // moving east at 0.2 m/s, reference at rest at the current position
  PositionReference r = hold(s);
  r.a[1] = 0.5f;
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
  const double e = 0.2 * static_cast<double>(p.lead_s);  // the position the lead predicts
  const double expected = 0.5 - static_cast<double>(p.horizontal.kp) * e - static_cast<double>(p.horizontal.kd) * 0.2;
  EXPECT_NEAR(c.accel_ned[1], expected, 1e-6);
  EXPECT_NEAR(c.phi_d_rad, expected / static_cast<double>(p.gravity_m_s2), 1e-6);  // east: roll right
}

// (4-9), (4-10): below the reference, more thrust; tilted, more by 1 / (cos phi cos theta); the
// PWM by the square root of the thrust ratio about hover.
TEST(PositionControl, AltitudeThrustAndTiltCompensation) {
  const PositionControlParams p = no_integrator();
  PositionControlState st;
  NavState s = at_rest(0.0);
  PositionReference r = hold(s);
  r.p[2] -= 0.05f;  // the reference is 5 cm higher
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
  const double g = static_cast<double>(p.gravity_m_s2);
  const double a_d = -static_cast<double>(p.vertical.kp) * 0.05;
  EXPECT_NEAR(c.accel_ned[2], a_d, 1e-5);
  EXPECT_NEAR(c.throttle_pwm, static_cast<double>(p.hover_pwm) * std::sqrt((g - a_d) / g), 0.5001);

  // Rolled by 20 deg at the reference: the thrust ratio 1 / cos(20 deg).
  NavState t = at_rest(0.0);
  const double half = 20.0 * kPi / 180.0 / 2.0;
  t.x.q[0] = static_cast<float>(std::cos(half));
  t.x.q[1] = static_cast<float>(std::sin(half));
  nav_rotation_from_quaternion(t.x.q, t.R);
  PositionControlState st2;
  position_control_step(p, st2, t.x, t.R, hold(t), 0.1f, 0, 0, c);
  EXPECT_NEAR(c.throttle_pwm, static_cast<double>(p.hover_pwm) / std::sqrt(std::cos(2.0 * half)), 0.5001);
}

// The setpoint the slot gets is referred to the slot filter: it adds the slot's angle minus the
// navigation filter's, here a slot filter 2 deg off in roll and the vehicle level.
TEST(PositionControl, SetpointIsReferredToTheSlotFilter) {
  const PositionControlParams p = no_integrator();
  PositionControlState st;
  const NavState s = at_rest(0.0);
  const auto two_deg_units = static_cast<int16_t>(std::lround(2.0 * kPi / 180.0 * static_cast<double>(p.roll_units_per_rad)));
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, hold(s), 0.1f, two_deg_units, 0, c);
  EXPECT_NEAR(c.roll_setpoint_units, two_deg_units, 1);
  EXPECT_EQ(c.pitch_setpoint_units, 0);
  EXPECT_NEAR(c.phi_d_rad, 0.0, 1e-9);
}

TEST(PositionControl, TiltIsLimitedAndTheIntegratorHoldsWhileItIs) {
  PositionControlParams p;
  PositionControlState st;
  const NavState s = at_rest(0.0);
  PositionReference r = hold(s);
  r.p[0] += 3.0f;  // 3 m short of it: far beyond the tilt limit
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
  EXPECT_TRUE(c.tilt_limited);
  EXPECT_NEAR(c.theta_d_rad, -p.tilt_limit_rad, 1e-7);
  EXPECT_EQ(st.integral[0], 0.0f);
  // Within the limit the integrator sums e dt.
  r = hold(s);
  r.p[0] += 0.1f;
  position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
  EXPECT_FALSE(c.tilt_limited);
  EXPECT_NEAR(st.integral[0], -0.01f, 1e-7);
}

TEST(PositionControl, AnIntegratorAtItsClampStaysThereWhileTheTiltIsCut) {
  // Held at its clamp and pushed further by this step's error, the integral must not move: undoing
  // the step by subtracting e dt after the clamp had swallowed it wound it back off the clamp.
  PositionControlParams p;
  PositionControlState st;
  const NavState s = at_rest(0.0);
  const float i_limit = p.horizontal.integral_limit / p.horizontal.ki;
  st.integral[0] = -i_limit;
  PositionReference r = hold(s);
  r.p[0] += 3.0f;  // e = -3 m, beyond the tilt limit, towards the clamp
  PositionCommand c;
  position_control_step(p, st, s.x, s.R, r, 0.1f, 0, 0, c);
  EXPECT_TRUE(c.tilt_limited);
  EXPECT_EQ(st.integral[0], -i_limit);
}

TEST(PositionControl, SmallAtanAgainstLibm) {
  for (double x = -0.6; x <= 0.6; x += 0.01) {
    EXPECT_NEAR(small_atan(static_cast<float>(x)), std::atan(x), x * x < 0.1225 ? 2e-5 : 3e-3) << x;
  }
}

// The handover: a command computed from the period ending at handover k acts from the slot after
// it until handover k + 1, and the period's sums reach the background whole.
TEST(Navigator, CommandOfAPeriodActsFromTheNextHandover) {
  NavigatorParams prm;
  prm.step_slots = 4;
  prm.ir_push_slots = 2;
  prm.control.hover_pwm = 120.0f;
  Navigator n;
  float P0[kNavPSize];
  float sigma[kNavStates];
  for (float& v : sigma) v = 0.1f;
  nav_diagonal_covariance(sigma, P0);
  NavNominal x0;
  x0.p[2] = -1.0f;
  navigator_init(n, x0, P0);
  n.reference.p[2] = -1.0f;
  n.reference.valid = true;
  const uint16_t raw[6] = {513, 512, 512, 512, 512, 512};
  const uint16_t ir[6] = {300, 300, 300, 300, 0, 300};
  for (int slot = 1; slot <= 3; ++slot) EXPECT_FALSE(navigator_slot(prm, n, raw, ir, 0, 0));
  EXPECT_EQ(n.acc.slots, 3);
  EXPECT_EQ(n.acc.gyro_counts[0], 3);
  EXPECT_EQ(n.acc.ir_n[0], 1);  // pushed at the 2nd slot
  EXPECT_EQ(n.acc.ir_n[4], 0);  // 0 counts: nothing seen
  ASSERT_TRUE(navigator_slot(prm, n, raw, ir, 0, 0));
  EXPECT_EQ(n.handed.slots, 4);
  EXPECT_EQ(n.handed.ir_n[0], 2);
  EXPECT_EQ(n.acc.slots, 0);
  EXPECT_FALSE(n.active.valid);  // nothing computed before the first handover
  ASSERT_TRUE(navigator_background(prm, n));
  EXPECT_FALSE(navigator_background(prm, n));  // one step a handover
  EXPECT_TRUE(n.next.valid);
  EXPECT_FALSE(n.active.valid);  // still waiting for the next handover
  for (int slot = 1; slot <= 3; ++slot) navigator_slot(prm, n, raw, ir, 0, 0);
  EXPECT_FALSE(n.active.valid);
  ASSERT_TRUE(navigator_slot(prm, n, raw, ir, 0, 0));
  EXPECT_TRUE(n.active.valid);
  EXPECT_EQ(n.overruns, 0);
  // A handover that finds the last period not stepped counts an overrun.
  for (int slot = 1; slot <= 4; ++slot) navigator_slot(prm, n, raw, ir, 0, 0);
  EXPECT_EQ(n.overruns, 1);
  EXPECT_EQ(n.steps, 1u);
}

}  // namespace
}  // namespace quadnav::onboard
