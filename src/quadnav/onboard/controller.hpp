// Feedback controller and motor mixing, thesis (8-10)..(8-13), gains of Table 8-3.
//
// Units (all integers): RC inputs are PPM pulse widths in timer ticks (0.5 us: Timer at
// 16 MHz / 8); angles are filter angle units (attitude_filter.hpp); rates are gyro counts with
// the static zero (and for p, q the estimated bias) removed; yaw is a binary angle (65536 = one
// turn); optional height and position in mm and mm/s (NED). Outputs are PWM compare values.
//
// Gains are Q8 (value * 256) int16, i.e. in [-128, 128) PWM counts per input unit. Each term
// gain * input is a 16x16 -> 32 product rounded to whole PWM counts (halves toward +infinity,
// a one-byte shift) before it is summed. Term inputs are int16; a difference of two int16
// (angle - setpoint, position - setpoint) is saturated to int16 first (+/-32767: 135 deg of
// angle, 32.8 m of position). Overflow: |gain * input| <= 2^30, each rounded term is below
// 2^22 and a command U of at most three terms below 2^24; the four U are saturated to int16,
// mixed in 32 bits and the motors saturated to [pwm_min, pwm_max].
//
// Sign convention (a deviation from (8-10) as printed, see docs/onboard.md): the states are
// signed along body FRD and the motors are numbered as in (3-37) - 1 front, 2 right, 3 rear,
// 4 left, 2 and 4 giving positive yaw torque - so the feedback terms are subtracted:
//   U_Roll = P_RC_Roll RC_Roll - P_phi (phi - phi_d) - P_p p        (and likewise pitch, yaw)
// With the printed "+" and positive Table 8-3 gains the loops would be unstable.
#ifndef QUADNAV_ONBOARD_CONTROLLER_HPP
#define QUADNAV_ONBOARD_CONTROLLER_HPP

#include <stdint.h>

#include "quadnav/onboard/fixed.hpp"
#include "quadnav/onboard/status.hpp"

namespace quadnav {
namespace onboard {

enum class ControlMode : uint8_t {
  rate_only,       // P_p, P_q, P_r and the RC terms (thesis Figure 8-3)
  rate_and_angle,  // plus P_phi, P_theta, P_psi (thesis Figure 8-4)
};

// PPM pulse widths as the input-capture timer measures them.
struct RcCommand {
  uint16_t throttle_ticks{2000};  // 1.0 ms = stick at the bottom
  uint16_t roll_ticks{3000};      // 1.5 ms = centred
  uint16_t pitch_ticks{3000};
  uint16_t yaw_ticks{3000};
};

// Optional outer loops (8-10 height part, 8-11, 8-12); not flown in the thesis.
struct OuterLoopInput {
  bool height_valid{false};
  int16_t z_mm{0};            // NED down position
  int16_t z_setpoint_mm{0};   // z_d
  int16_t z_rate_mm_s{0};     // z_dot
  bool position_valid{false};
  int16_t x_mm{0};            // NED north
  int16_t x_setpoint_mm{0};
  int16_t x_rate_mm_s{0};
  int16_t y_mm{0};            // NED east
  int16_t y_setpoint_mm{0};
  int16_t y_rate_mm_s{0};
  // The navigation step's nested position and altitude loops (4-5...4-10, position_control.hpp)
  // give the roll and pitch setpoints and the throttle directly; they take the place of (8-11),
  // (8-12) and the throttle row of (8-10). Checked before position_valid and height_valid.
  bool setpoint_valid{false};
  int16_t roll_setpoint_units{0};   // phi_d [roll units]
  int16_t pitch_setpoint_units{0};  // theta_d [pitch units]
  int16_t throttle_pwm{0};          // U_throttle [PWM counts]
};

// What the pilot and the optional outer loops ask for.
struct ControllerCommand {
  RcCommand rc;
  int16_t yaw_setpoint_bam{0};  // psi_d (the thesis sets it to zero)
  OuterLoopInput outer;
};

// What the filters estimated in this slot.
struct AttitudeEstimate {
  int16_t roll_units{0};         // phi from the filter
  int16_t pitch_units{0};        // theta from the filter
  int16_t yaw_bam{0};            // psi from the magnetometer
  int16_t rate_roll_counts{0};   // p, bias corrected
  int16_t rate_pitch_counts{0};  // q, bias corrected
  int16_t rate_yaw_counts{0};    // r, static zero removed
};

// Table 8-3, Q8. The thesis gives no units; ours are stated per gain.
struct ControllerGains {
  int16_t rate_roll_q8{2560};     // P_p = 10 PWM per gyro-X count
  int16_t rate_pitch_q8{2560};    // P_q = 10 PWM per gyro-Y count
  int16_t rate_yaw_q8{1280};      // P_r = 5 PWM per gyro-Z count
  int16_t angle_roll_q8{40};      // P_phi = 20/128 PWM per roll angle unit
  int16_t angle_pitch_q8{40};     // P_theta = 20/128 PWM per pitch angle unit
  int16_t angle_yaw_q8{7};        // P_psi = 5 PWM per degree = 0.02747 per BAM (Q8: 7.03)
  int16_t rc_throttle_q8{43};     // P_RC_Throttle = 1/6 (Q8: 42.67)
  int16_t rc_roll_q8{-32};        // P_RC_Roll = -1/8
  int16_t rc_pitch_q8{-32};       // P_RC_Pitch = -1/8
  int16_t rc_yaw_q8{32};          // P_RC_Yaw = 1/8
  int16_t height_q8{0};           // P_z [PWM per mm], (8-10); 0 = off, as flown
  int16_t climb_rate_q8{0};       // P_z_dot [PWM per mm/s]
  int16_t position_y_q8{0};       // P_y [roll units per mm], (8-11)
  int16_t velocity_y_q8{0};       // P_y_dot [roll units per mm/s]
  int16_t position_x_q8{0};       // P_x [pitch units per mm], (8-12)
  int16_t velocity_x_q8{0};       // P_x_dot [pitch units per mm/s]
};

struct ControllerParams {
  ControllerGains gains;
  ControlMode mode{ControlMode::rate_and_angle};
  uint16_t rc_neutral_ticks{3000};        // stick centre of roll, pitch, yaw (1.5 ms)
  uint16_t rc_stick_span_ticks{1000};     // |stick - centre| saturates here (0.5 ms)
  uint16_t rc_throttle_min_ticks{2000};   // throttle stick bottom (1.0 ms)
  uint16_t rc_throttle_span_ticks{2000};  // throttle saturates at min + span
  int16_t pwm_min{0};                     // motor compare value range (8-bit timers)
  int16_t pwm_max{255};
  int16_t roll_setpoint_limit{2422};      // |phi_d| from (8-11) [roll units] (10 deg)
  int16_t pitch_setpoint_limit{2316};     // |theta_d| from (8-12) [pitch units] (10 deg)
};

struct ControllerOutput {
  int16_t u_throttle{0};  // (8-10), PWM counts, saturated to int16
  int16_t u_roll{0};
  int16_t u_pitch{0};
  int16_t u_yaw{0};
  uint16_t motor_pwm[4]{0, 0, 0, 0};  // (8-13), motors 1..4, in [pwm_min, pwm_max]
};

ParamStatus controller_params_check(const ControllerParams& params);

// (8-10)..(8-13). Any input is accepted (see the overflow note above).
void controller_step(const ControllerParams& params, const ControllerCommand& command,
                     const AttitudeEstimate& estimate, ControllerOutput& output);

// gain (Q8) * x, rounded to whole PWM counts: a 16x16 -> 32 product and a one-byte shift.
template <typename W>
inline W controller_term(int16_t gain_q8, int16_t x) {
  return shift_round<8>(W(mul16(gain_q8, x)));
}

// One of the roll, pitch, yaw rows of (8-10):
//   U = P_RC RC - [P_angle angle_error] - P_rate rate.
template <typename W>
inline W controller_axis(int16_t rc_gain_q8, int16_t rc, int16_t rate_gain_q8, int16_t rate,
                         bool angle_feedback, int16_t angle_gain_q8, int16_t angle_error) {
  W u = controller_term<W>(rc_gain_q8, rc) - controller_term<W>(rate_gain_q8, rate);
  if (angle_feedback) u = u - controller_term<W>(angle_gain_q8, angle_error);
  return u;
}

// a - b saturated to int16.
inline int16_t sat_diff16(int16_t a, int16_t b) { return sat16(int32_t{a} - int32_t{b}); }

// Stick deviation ticks - neutral saturated to +/-span, in 16-bit unsigned arithmetic.
inline int16_t rc_stick(uint16_t ticks, uint16_t neutral, uint16_t span) {
  if (ticks >= neutral) {
    const auto d = static_cast<uint16_t>(ticks - neutral);
    return static_cast<int16_t>(d < span ? d : span);
  }
  const auto d = static_cast<uint16_t>(neutral - ticks);
  return static_cast<int16_t>(-static_cast<int16_t>(d < span ? d : span));
}

// Throttle ticks - minimum saturated to [0, span].
inline int16_t rc_throttle(uint16_t ticks, uint16_t minimum, uint16_t span) {
  if (ticks <= minimum) return 0;
  const auto d = static_cast<uint16_t>(ticks - minimum);
  return static_cast<int16_t>(d < span ? d : span);
}

// The step written once for any accumulator type W (int32_t on the target, a checked int64
// shadow in the host tests).
template <typename W>
inline void controller_update(const ControllerParams& params, const ControllerCommand& cmd,
                              const AttitudeEstimate& est, ControllerOutput& out) {
  const ControllerGains& g = params.gains;
  const bool angle_feedback = params.mode == ControlMode::rate_and_angle;
  const OuterLoopInput& outer = cmd.outer;
  // RC sticks relative to centre / bottom, saturated to their spans (<= 4000 ticks).
  const int16_t rc_thr =
      rc_throttle(cmd.rc.throttle_ticks, params.rc_throttle_min_ticks, params.rc_throttle_span_ticks);
  const uint16_t neutral = params.rc_neutral_ticks;
  const uint16_t span = params.rc_stick_span_ticks;
  const int16_t rc_roll = rc_stick(cmd.rc.roll_ticks, neutral, span);
  const int16_t rc_pitch = rc_stick(cmd.rc.pitch_ticks, neutral, span);
  const int16_t rc_yaw = rc_stick(cmd.rc.yaw_ticks, neutral, span);

  // (8-10) throttle with the optional height feedback P_z (z - z_d) + P_zdot z_dot.
  W u_throttle = controller_term<W>(g.rc_throttle_q8, rc_thr);
  if (outer.setpoint_valid) {
    u_throttle = W(int32_t{outer.throttle_pwm});
  } else if (outer.height_valid) {
    u_throttle = u_throttle +
                 controller_term<W>(g.height_q8, sat_diff16(outer.z_mm, outer.z_setpoint_mm)) +
                 controller_term<W>(g.climb_rate_q8, outer.z_rate_mm_s);
  }

  // (8-11), (8-12): desired roll and pitch from the position error, saturated.
  int16_t roll_setpoint = 0;
  int16_t pitch_setpoint = 0;
  if (outer.setpoint_valid) {
    roll_setpoint = outer.roll_setpoint_units;
    pitch_setpoint = outer.pitch_setpoint_units;
  } else if (outer.position_valid) {
    const W roll_lim = W(int32_t{params.roll_setpoint_limit});
    const W pitch_lim = W(int32_t{params.pitch_setpoint_limit});
    roll_setpoint = static_cast<int16_t>(static_cast<int32_t>(clamp(
        controller_term<W>(g.position_y_q8, sat_diff16(outer.y_mm, outer.y_setpoint_mm)) +
            controller_term<W>(g.velocity_y_q8, outer.y_rate_mm_s),
        -roll_lim, roll_lim)));
    pitch_setpoint = static_cast<int16_t>(static_cast<int32_t>(clamp(
        controller_term<W>(g.position_x_q8, sat_diff16(outer.x_mm, outer.x_setpoint_mm)) +
            controller_term<W>(g.velocity_x_q8, outer.x_rate_mm_s),
        -pitch_lim, pitch_lim)));
  }

  // (8-10) roll, pitch, yaw: RC term minus angle and rate feedback (FRD signs, see above).
  // The heading error is psi - psi_d wrapped into [-pi, pi).
  const W u_roll = controller_axis<W>(g.rc_roll_q8, rc_roll, g.rate_roll_q8, est.rate_roll_counts,
                                      angle_feedback, g.angle_roll_q8,
                                      sat_diff16(est.roll_units, roll_setpoint));
  const W u_pitch = controller_axis<W>(g.rc_pitch_q8, rc_pitch, g.rate_pitch_q8,
                                       est.rate_pitch_counts, angle_feedback, g.angle_pitch_q8,
                                       sat_diff16(est.pitch_units, pitch_setpoint));
  const W u_yaw = controller_axis<W>(
      g.rc_yaw_q8, rc_yaw, g.rate_yaw_q8, est.rate_yaw_counts, angle_feedback, g.angle_yaw_q8,
      wrap16(int32_t{est.yaw_bam} - int32_t{cmd.yaw_setpoint_bam}));

  out.u_throttle = sat16(static_cast<int32_t>(u_throttle));
  out.u_roll = sat16(static_cast<int32_t>(u_roll));
  out.u_pitch = sat16(static_cast<int32_t>(u_pitch));
  out.u_yaw = sat16(static_cast<int32_t>(u_yaw));

  // (8-13) mixing, motors numbered as in (3-37).
  const W lo = W(int32_t{params.pwm_min});
  const W hi = W(int32_t{params.pwm_max});
  const W motor[4] = {
      u_throttle + u_pitch - u_yaw,  // 1 front
      u_throttle - u_roll + u_yaw,   // 2 right
      u_throttle - u_pitch - u_yaw,  // 3 rear
      u_throttle + u_roll + u_yaw,   // 4 left
  };
  for (int i = 0; i < 4; ++i) {
    out.motor_pwm[i] = static_cast<uint16_t>(static_cast<int32_t>(clamp(motor[i], lo, hi)));
  }
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_CONTROLLER_HPP
