// Feedback controller and mixing (8-10)..(8-13): the gains of Table 8-3, the signs of the
// feedback, the modes, the optional outer loops and the saturation to the PWM range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "quadnav/onboard/controller.hpp"

namespace quadnav::onboard {
namespace {

// Torques the (3-37) layout makes from the motor commands (1 front, 2 right, 3 rear, 4 left).
int roll_torque(const ControllerOutput& o) { return o.motor_pwm[3] - o.motor_pwm[1]; }
int pitch_torque(const ControllerOutput& o) { return o.motor_pwm[0] - o.motor_pwm[2]; }
int yaw_torque(const ControllerOutput& o) {
  return o.motor_pwm[1] + o.motor_pwm[3] - o.motor_pwm[0] - o.motor_pwm[2];
}

struct Case {
  ControllerCommand cmd;
  AttitudeEstimate est;
};

Case hover_input() {
  Case in;
  in.cmd.rc.throttle_ticks = 3000;  // mid stick: 1000 ticks * 43/256 = 168 PWM
  return in;
}

ControllerOutput run(const ControllerParams& p, const Case& in) {
  ControllerOutput o;
  controller_step(p, in.cmd, in.est, o);
  return o;
}

TEST(Controller, GainsAreTable8_3) {
  const ControllerGains g;
  EXPECT_DOUBLE_EQ(g.rate_roll_q8 / 256.0, 10.0);
  EXPECT_DOUBLE_EQ(g.rate_pitch_q8 / 256.0, 10.0);
  EXPECT_DOUBLE_EQ(g.rate_yaw_q8 / 256.0, 5.0);
  EXPECT_DOUBLE_EQ(g.angle_roll_q8 / 256.0, 20.0 / 128.0);
  EXPECT_DOUBLE_EQ(g.angle_pitch_q8 / 256.0, 20.0 / 128.0);
  EXPECT_NEAR(g.angle_yaw_q8 / 256.0, 5.0 * 360.0 / 65536.0, 0.005 * 5.0 * 360.0 / 65536.0);
  EXPECT_NEAR(g.rc_throttle_q8 / 256.0, 1.0 / 6.0, 0.5 / 256.0);
  EXPECT_DOUBLE_EQ(g.rc_roll_q8 / 256.0, -1.0 / 8.0);
  EXPECT_DOUBLE_EQ(g.rc_pitch_q8 / 256.0, -1.0 / 8.0);
  EXPECT_DOUBLE_EQ(g.rc_yaw_q8 / 256.0, 1.0 / 8.0);
  EXPECT_EQ(controller_params_check(ControllerParams{}), ParamStatus::ok);
}

TEST(Controller, CentredSticksLevelAndStillGiveEqualMotors) {
  const ControllerOutput o = run(ControllerParams{}, hover_input());
  EXPECT_EQ(o.u_throttle, 168);  // 1000 * 43 / 256 = 167.97
  for (int m = 0; m < 4; ++m) EXPECT_EQ(o.motor_pwm[m], 168);
  EXPECT_EQ(o.u_roll, 0);
  EXPECT_EQ(o.u_pitch, 0);
  EXPECT_EQ(o.u_yaw, 0);
}

TEST(Controller, FeedbackOpposesAttitudeAndRate) {
  const ControllerParams p;
  Case in = hover_input();
  in.est.roll_units = 1000;  // 4 deg right wing down
  EXPECT_LT(roll_torque(run(p, in)), 0);
  in = hover_input();
  in.est.rate_roll_counts = 3;
  EXPECT_LT(roll_torque(run(p, in)), 0);
  in = hover_input();
  in.est.pitch_units = -1000;  // nose down
  EXPECT_GT(pitch_torque(run(p, in)), 0);
  in = hover_input();
  in.est.rate_pitch_counts = 3;
  EXPECT_LT(pitch_torque(run(p, in)), 0);
  in = hover_input();
  in.est.yaw_bam = 1820;  // 10 deg right of the setpoint
  EXPECT_LT(yaw_torque(run(p, in)), 0);
  in = hover_input();
  in.est.rate_yaw_counts = -4;
  EXPECT_GT(yaw_torque(run(p, in)), 0);
}

TEST(Controller, TermsAreTheGainsTimesTheirInputs) {
  const ControllerParams p;
  Case in = hover_input();
  in.est.rate_roll_counts = 2;       // -10 * 2 = -20
  in.est.roll_units = 64;            // -20/128 * 64 = -10
  in.cmd.rc.roll_ticks = 3000 - 80;  // -1/8 * -80 = +10
  in.est.rate_pitch_counts = -1;     // +10
  in.cmd.rc.yaw_ticks = 3000 + 160;  // +20
  in.est.rate_yaw_counts = 1;        // -5
  const ControllerOutput o = run(p, in);
  EXPECT_EQ(o.u_roll, -20);
  EXPECT_EQ(o.u_pitch, 10);
  EXPECT_EQ(o.u_yaw, 15);
  // (8-13)
  EXPECT_EQ(o.motor_pwm[0], 168 + 10 - 15);
  EXPECT_EQ(o.motor_pwm[1], 168 + 20 + 15);
  EXPECT_EQ(o.motor_pwm[2], 168 - 10 - 15);
  EXPECT_EQ(o.motor_pwm[3], 168 - 20 + 15);
}

TEST(Controller, RateOnlyModeIgnoresTheAngles) {
  ControllerParams p;
  p.mode = ControlMode::rate_only;
  Case in = hover_input();
  in.est.rate_roll_counts = 2;
  const ControllerOutput base = run(p, in);
  in.est.roll_units = 3000;
  in.est.pitch_units = -3000;
  in.est.yaw_bam = 9000;
  const ControllerOutput tilted = run(p, in);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(base.motor_pwm[m], tilted.motor_pwm[m]);
  p.mode = ControlMode::rate_and_angle;
  EXPECT_NE(run(p, in).motor_pwm[1], base.motor_pwm[1]);
}

TEST(Controller, YawErrorWrapsAroundTheCircle) {
  const ControllerParams p;
  Case in = hover_input();
  in.est.yaw_bam = static_cast<int16_t>(32767 - 182);        // +179 deg
  in.cmd.yaw_setpoint_bam = static_cast<int16_t>(-32768 + 182);  // -179 deg: error is -2 deg
  const ControllerOutput o = run(p, in);
  EXPECT_GT(o.u_yaw, 0);
  EXPECT_LE(o.u_yaw, 11);  // 5 PWM per degree * 2 deg
}

TEST(Controller, SaturatesToThePwmRange) {
  ControllerParams p;
  Case in;
  in.cmd.rc.throttle_ticks = 4000;  // full stick: 333 > 255
  ControllerOutput o = run(p, in);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(o.motor_pwm[m], 255);
  in.cmd.rc.throttle_ticks = 0;  // below the minimum: 0
  o = run(p, in);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(o.motor_pwm[m], 0);
  in = hover_input();
  in.est.rate_roll_counts = 500;  // huge roll rate: right motor to max, left to min
  o = run(p, in);
  EXPECT_EQ(o.motor_pwm[1], 255);
  EXPECT_EQ(o.motor_pwm[3], 0);
  EXPECT_EQ(o.u_roll, -5000);
  p.pwm_min = 20;
  p.pwm_max = 200;
  o = run(p, in);
  EXPECT_EQ(o.motor_pwm[1], 200);
  EXPECT_EQ(o.motor_pwm[3], 20);
  // Sticks beyond their span saturate too.
  in = hover_input();
  in.cmd.rc.roll_ticks = 65535;
  EXPECT_EQ(run(ControllerParams{}, in).u_roll, -125);  // -1/8 * 1000 ticks
}

TEST(Controller, OptionalHeightAndPositionFeedback) {
  ControllerParams p;
  p.gains.height_q8 = 128;       // 0.5 PWM per mm
  p.gains.climb_rate_q8 = 64;    // 0.25 PWM per mm/s
  p.gains.position_y_q8 = -256;  // -1 roll unit per mm east of the setpoint
  p.gains.position_x_q8 = 256;   // +1 pitch unit per mm north of the setpoint
  Case in = hover_input();
  const ControllerOutput off = run(p, in);
  in.cmd.outer.height_valid = true;
  in.cmd.outer.z_mm = 100;  // 10 cm below the setpoint (NED z down): more throttle
  in.cmd.outer.z_rate_mm_s = 40;
  EXPECT_EQ(run(p, in).u_throttle, off.u_throttle + 50 + 10);
  in = hover_input();
  in.cmd.outer.position_valid = true;
  in.cmd.outer.y_mm = 200;  // east of the setpoint: phi_d = -200 units, roll command to the left
  ControllerOutput o = run(p, in);
  EXPECT_EQ(o.u_roll, -31);  // -P_phi (phi - phi_d) = -40/256 * 200 = -31.25
  EXPECT_LT(roll_torque(o), roll_torque(off) + 1);
  // phi_d saturates at roll_setpoint_limit.
  in.cmd.outer.y_mm = 30000;
  o = run(p, in);
  EXPECT_EQ(o.u_roll, -static_cast<int16_t>(std::lround(40.0 * p.roll_setpoint_limit / 256.0)));
  in = hover_input();
  in.cmd.outer.position_valid = true;
  in.cmd.outer.x_mm = 100;  // north of the setpoint: theta_d = +100 units (nose up, fly back)
  EXPECT_GT(pitch_torque(run(p, in)), 0);
}

TEST(Controller, ParameterCheck) {
  ControllerParams p;
  p.pwm_min = 300;
  EXPECT_EQ(controller_params_check(p), ParamStatus::bad_pwm_range);
  p = ControllerParams{};
  p.rc_stick_span_ticks = 0;
  EXPECT_EQ(controller_params_check(p), ParamStatus::bad_rc_range);
  p = ControllerParams{};
  p.roll_setpoint_limit = -1;
  EXPECT_EQ(controller_params_check(p), ParamStatus::bad_setpoint_limit);
}

}  // namespace
}  // namespace quadnav::onboard
