#include "quadnav/onboard/position_control.hpp"

namespace quadnav {
namespace onboard {
namespace {

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

bool finite(float v) { return v == v && v - v == 0.0f; }  // not NaN, not +-inf (no libm)

bool gains_ok(const PositionLoopGains& g) {
  return finite(g.kp) && finite(g.kd) && finite(g.ki) && finite(g.integral_limit) && g.kp >= 0.0f &&
         g.kd >= 0.0f && g.ki >= 0.0f && g.integral_limit >= 0.0f;
}

// Rounded to the nearest integer, saturated to [-limit, limit].
int16_t units(float value_rad, float units_per_rad, int16_t limit) {
  const float u = clampf(value_rad * units_per_rad, -static_cast<float>(limit), static_cast<float>(limit));
  return static_cast<int16_t>(u < 0.0f ? u - 0.5f : u + 0.5f);
}

}  // namespace

float small_atan(float x) {
  const float x2 = x * x;
  // x - x^3/3 + x^5/5 - x^7/7 + x^9/9, Horner form.
  return x * (1.0f + x2 * (-1.0f / 3.0f + x2 * (1.0f / 5.0f + x2 * (-1.0f / 7.0f + x2 * (1.0f / 9.0f)))));
}

uint8_t position_control_params_ok(const PositionControlParams& prm) {
  if (!gains_ok(prm.horizontal) || !gains_ok(prm.vertical)) return 0;
  if (!finite(prm.gravity_m_s2) || !(prm.gravity_m_s2 > 0.0f)) return 0;
  if (!finite(prm.tilt_limit_rad) || !(prm.tilt_limit_rad > 0.0f) || prm.tilt_limit_rad > 0.5f) return 0;
  if (!finite(prm.climb_accel_limit_m_s2) || !(prm.climb_accel_limit_m_s2 > 0.0f) ||
      !(prm.climb_accel_limit_m_s2 < prm.gravity_m_s2)) {
    return 0;
  }
  if (!finite(prm.lead_s) || prm.lead_s < 0.0f) return 0;
  if (prm.pwm_min >= prm.pwm_max || !finite(prm.hover_pwm) || !(prm.hover_pwm > static_cast<float>(prm.pwm_min)) ||
      !(prm.hover_pwm < static_cast<float>(prm.pwm_max))) {
    return 0;
  }
  if (!(prm.roll_units_per_rad > 0.0f) || !(prm.pitch_units_per_rad > 0.0f) || !finite(prm.roll_units_per_rad) ||
      !finite(prm.pitch_units_per_rad)) {
    return 0;
  }
  return prm.roll_setpoint_limit > 0 && prm.pitch_setpoint_limit > 0 ? 1 : 0;
}

void position_control_step(const PositionControlParams& prm, PositionControlState& st, const NavNominal& x,
                           const float R[9], const PositionReference& ref, float dt_s, int16_t slot_roll_units,
                           int16_t slot_pitch_units, PositionCommand& out) {
  out = PositionCommand{};
  if (!ref.valid) return;
  const float g = prm.gravity_m_s2;

  // (4-5), (4-6), (4-9) as accelerations, on the estimate predicted over the lead.
  float a[3];
  float e[3];
  bool tilt_limited = false;
  // The horizontal integrals before this step: kept if the tilt is cut below (anti-windup).
  const float integral_before[2] = {st.integral[0], st.integral[1]};
  for (uint8_t k = 0; k < 3; ++k) {
    const PositionLoopGains& gk = k < 2 ? prm.horizontal : prm.vertical;
    e[k] = x.p[k] + x.v[k] * prm.lead_s - ref.p[k];
    const float e_dot = x.v[k] - ref.v[k];
    const float i_limit = gk.ki > 0.0f ? gk.integral_limit / gk.ki : 0.0f;
    st.integral[k] = clampf(st.integral[k] + e[k] * dt_s, -i_limit, i_limit);
    a[k] = ref.a[k] - gk.kp * e[k] - gk.kd * e_dot - gk.ki * st.integral[k];
  }
  a[2] = clampf(a[2], -prm.climb_accel_limit_m_s2, prm.climb_accel_limit_m_s2);

  // (4-7), (4-8): the heading from the body x axis on the horizontal (R's first column).
  const float hn2 = R[0] * R[0] + R[3] * R[3];
  float hn = 1.0f;
  float he = 0.0f;
  if (hn2 > 1e-6f) {
    const float k = nav_rsqrt(hn2);
    hn = R[0] * k;
    he = R[3] * k;
  }
  float theta_d = -(hn * a[0] + he * a[1]) / g;
  float phi_d = (-he * a[0] + hn * a[1]) / g;
  const float lim = prm.tilt_limit_rad;
  if (theta_d > lim || theta_d < -lim || phi_d > lim || phi_d < -lim) {
    tilt_limited = true;
    theta_d = clampf(theta_d, -lim, lim);
    phi_d = clampf(phi_d, -lim, lim);
    // No integration while the tilt is cut (anti-windup): the horizontal integrals stay where they
    // were. (Subtracting this step's e dt instead moved an integral held at its clamp back off it.)
    for (uint8_t k = 0; k < 2; ++k) st.integral[k] = integral_before[k];
  }

  // The navigation filter's tilt (3-5): phi = atan(R32 / R33), theta = -asin(R31)
  // = -atan(R31 / sqrt(R32^2 + R33^2)); both small here (the slot limits its setpoints to 10 deg).
  const float c2 = R[7] * R[7] + R[8] * R[8];
  const float phi_nav = R[8] > 0.1f ? small_atan(clampf(R[7] / R[8], -0.6f, 0.6f)) : 0.0f;
  const float theta_nav = c2 > 0.01f ? small_atan(clampf(-R[6] * nav_rsqrt(c2), -0.6f, 0.6f)) : 0.0f;
  const float phi_slot = static_cast<float>(slot_roll_units) / prm.roll_units_per_rad;
  const float theta_slot = static_cast<float>(slot_pitch_units) / prm.pitch_units_per_rad;

  // (4-10): thrust per mass along -z_body, then the PWM for it: thrust ~ Omega^2 ~ PWM^2 about
  // hover (the altitude integrator takes up what that leaves).
  const float cos_tilt = R[8] > 0.5f ? R[8] : 0.5f;
  const float ratio = (g - a[2]) / (g * cos_tilt);  // > 0: |a_d| < g
  const float pwm = prm.hover_pwm * ratio * nav_rsqrt(ratio);
  const float pwm_c = clampf(pwm, static_cast<float>(prm.pwm_min), static_cast<float>(prm.pwm_max));

  out.valid = true;
  out.roll_setpoint_units = units(phi_d + (phi_slot - phi_nav), prm.roll_units_per_rad, prm.roll_setpoint_limit);
  out.pitch_setpoint_units =
      units(theta_d + (theta_slot - theta_nav), prm.pitch_units_per_rad, prm.pitch_setpoint_limit);
  out.throttle_pwm = static_cast<int16_t>(pwm_c + 0.5f);
  for (uint8_t k = 0; k < 3; ++k) out.accel_ned[k] = a[k];
  out.phi_d_rad = phi_d;
  out.theta_d_rad = theta_d;
  out.tilt_limited = tilt_limited;
}

}  // namespace onboard
}  // namespace quadnav
