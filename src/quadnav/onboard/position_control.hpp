// Position control on the onboard estimate (issue 16 item 3): the nested horizontal position loop
// (4-5)...(4-8) and the altitude loop (4-9), (4-10) of the thesis, run in the navigation step
// (navigator.hpp) on the navigation filter's estimate, at the navigation rate, feeding the 381-Hz
// attitude controller (8-10) the roll and pitch setpoints and the throttle
// (OuterLoopInput::setpoint_valid).
//
// Float, like the navigation filter (soft float on the AVR; the slot stays integer): a few hundred
// float operations a step, next to the filter's ~7000. Freestanding: <stdint.h> only, no libm.
//
// The laws, in NED with e = x - x_d, per axis k of (north, east, down):
//   a_k = a_d,k - kp e_k - kd (v_k - v_d,k) - ki I_k           (4-5), (4-6), (4-9) as accelerations
//   theta_d = -(h_n a_n + h_e a_e) / g,  phi_d = (-h_e a_n + h_n a_e) / g   (4-7), (4-8) as
//                                          corrected in docs/control.md (the printed signs of sin psi)
//   thrust / m = (g - a_d) / (cos phi cos theta)                 (4-10), cos phi cos theta = R(3,3)
// where (h_n, h_e) is the body x axis projected on the horizontal (cos psi, sin psi without trig).
// Gains are accelerations per metre (kp = w^2), per m/s (kd = 2 zeta w) and per metre second
// (ki), so that they do not depend on the vehicle's mass; Table 4-1's are forces and angles of the
// 100-Hz loop and are not stable at 10 Hz with a period's latency (docs/onboard.md, "Position
// control").
//
// Latency: the command of a step computed from the estimate at the step's time t is applied from
// the next step (t + T, the step runs in the background) until t + 2 T. So the estimate is first
// predicted over lead_s (1.5 T: the middle of the period the command acts in) with its own
// velocity, and the reference is given for that time (t + lead_s).
//
// The tilt setpoint is referred to the slot's attitude filter: the slot drives its own estimate to
// the setpoint, so the setpoint it gets is theta_d + (theta_slot - theta_nav), the navigation
// filter's view of the slot filter's error (its tilt from the accelerometer is off while the
// vehicle accelerates) at the step's time.
#ifndef QUADNAV_ONBOARD_POSITION_CONTROL_HPP
#define QUADNAV_ONBOARD_POSITION_CONTROL_HPP

#include <stdint.h>

#include "quadnav/onboard/nav_filter.hpp"

namespace quadnav {
namespace onboard {

struct PositionLoopGains {
  float kp{1.0f};              // [1/s^2]: w^2
  float kd{2.0f};              // [1/s]: 2 zeta w
  float ki{0.0f};              // [1/s^3]
  float integral_limit{0.5f};  // |ki I| <= this [m/s^2]
};

// Defaults: docs/onboard.md, "Position control" (w = 1.5 rad/s horizontal, 4 rad/s vertical,
// critically damped; a slow integrator on each).
struct PositionControlParams {
  PositionLoopGains horizontal{2.25f, 3.0f, 0.2f, 0.5f};
  PositionLoopGains vertical{16.0f, 8.0f, 0.5f, 1.0f};
  float gravity_m_s2{9.806f};
  float tilt_limit_rad{0.1745329f};      // |phi_d|, |theta_d| <= this (10 deg, as (8-11), (8-12))
  float climb_accel_limit_m_s2{4.0f};    // |a_d| (down) <= this
  float lead_s{0.1455f};                 // 1.5 navigation periods (37 slots; hil::navigator_params sets it)
  float hover_pwm{128.0f};               // the PWM that carries the weight at rest (not rounded)
  int16_t pwm_min{0};
  int16_t pwm_max{255};
  float roll_units_per_rad{13876.0f};    // slot angle units (attitude_filter.hpp)
  float pitch_units_per_rad{13269.0f};
  int16_t roll_setpoint_limit{2422};     // the slot's own limits (ControllerParams)
  int16_t pitch_setpoint_limit{2316};
};

// Where the vehicle should be at the time the command acts (t + lead_s); a_d non-zero only for
// trajectories with an acceleration (minimum jerk).
struct PositionReference {
  float p[3]{0.0f, 0.0f, 0.0f};  // NED [m]
  float v[3]{0.0f, 0.0f, 0.0f};  // [m/s]
  float a[3]{0.0f, 0.0f, 0.0f};  // [m/s^2]
  bool valid{false};             // false: no command (the pilot's sticks fly)
};

struct PositionControlState {
  float integral[3]{0.0f, 0.0f, 0.0f};  // of e [m s]
};

// What the step asks of the slot, and what it computed (for logs and tests).
struct PositionCommand {
  bool valid{false};
  int16_t roll_setpoint_units{0};
  int16_t pitch_setpoint_units{0};
  int16_t throttle_pwm{0};
  float accel_ned[3]{0.0f, 0.0f, 0.0f};  // a_k above [m/s^2]
  float phi_d_rad{0.0f};                 // before the referral to the slot filter
  float theta_d_rad{0.0f};
  bool tilt_limited{false};
};

// 1 on success; 0 for a non-positive period or gravity, non-finite gains, a PWM range that does
// not contain hover_pwm.
uint8_t position_control_params_ok(const PositionControlParams& prm);

// One step at the navigation rate. x and R: the estimate at the step's time; dt_s the period
// since the last step (for the integrators); slot_roll_units, slot_pitch_units the slot filter's
// angles at the same time.
void position_control_step(const PositionControlParams& prm, PositionControlState& st, const NavNominal& x,
                           const float R[9], const PositionReference& ref, float dt_s, int16_t slot_roll_units,
                           int16_t slot_pitch_units, PositionCommand& out);

// atan(x) for |x| <= 0.6 by its odd series to x^9 (error < 3e-3 rad at 0.6, 1e-5 at 0.35, the
// tangent of 20 deg); no libm on the target.
float small_atan(float x);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_POSITION_CONTROL_HPP
