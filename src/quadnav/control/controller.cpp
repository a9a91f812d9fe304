#include "quadnav/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadnav::control {

namespace {

// r1 = U1 cos(phi) cos(theta) - m g: zero thrust at the bottom, full thrust when level at the top.
PidParams altitude_params(const ControllerParams& p) {
  PidParams z = p.z;
  const double weight_N = p.mass_kg * p.gravity_m_s2;
  const double max_thrust_N = Mixer(p.mixer).max_thrust_N();
  z.output_min = std::max(z.output_min, -weight_N);
  z.output_max = std::min(z.output_max, max_thrust_N - weight_N);
  return z;
}

}  // namespace

void validate(const ControllerParams& p) {
  if (!(std::isfinite(p.mass_kg) && p.mass_kg > 0.0)) {
    throw std::invalid_argument("controller.mass_kg must be finite and > 0");
  }
  if (!(std::isfinite(p.gravity_m_s2) && p.gravity_m_s2 > 0.0)) {
    throw std::invalid_argument("controller.gravity_m_s2 must be finite and > 0");
  }
  if (!(p.tilt_limit_rad > 0.0 && p.tilt_limit_rad < math::deg_to_rad(90.0))) {
    throw std::invalid_argument("controller.tilt_limit_rad must be in (0, pi/2)");
  }
  if (!(p.min_cos_tilt > 0.0 && p.min_cos_tilt <= 1.0)) {
    throw std::invalid_argument("controller.min_cos_tilt must be in (0, 1]");
  }
  validate(p.roll, "controller.roll");
  validate(p.pitch, "controller.pitch");
  validate(p.yaw, "controller.yaw");
  validate(p.x, "controller.x");
  validate(p.y, "controller.y");
  validate(p.z, "controller.z");
  validate(p.velocity_observer, "controller.velocity_observer");
  validate(p.mixer);
  const double weight_N = p.mass_kg * p.gravity_m_s2;
  if (!(Mixer(p.mixer).max_thrust_N() > weight_N)) {
    throw std::invalid_argument(
        "controller: 4 b Omega_max^2 must exceed m g, or the vehicle cannot hover");
  }
}

namespace {
const ControllerParams& validated(const ControllerParams& p) {
  validate(p);
  return p;
}
}  // namespace

CascadedController::CascadedController(const ControllerParams& params)
    : params_(validated(params)),
      mixer_(params_.mixer),
      x_(params_.x),
      y_(params_.y),
      z_(altitude_params(params_)),
      roll_(params_.roll),
      pitch_(params_.pitch),
      yaw_(params_.yaw),
      observer_(params_.velocity_observer, params_.mass_kg, params_.gravity_m_s2) {}

ControllerParams with_loops(const ControllerParams& base, const EstimateLoops& loops) {
  ControllerParams c = base;
  c.roll = loops.roll;
  c.pitch = loops.pitch;
  c.yaw = loops.yaw;
  c.x = loops.x;
  c.y = loops.y;
  c.z = loops.z;
  c.x.output_min = c.y.output_min = -base.tilt_limit_rad;
  c.x.output_max = c.y.output_max = base.tilt_limit_rad;
  c.velocity_observer = loops.velocity_observer;
  c.acceleration_feedforward = loops.acceleration_feedforward;
  c.disturbance_feedforward = loops.disturbance_feedforward;
  return c;
}

ControllerOutput CascadedController::update(const NavState& state, const Reference& reference,
                                            double dt_s) {
  if (!(state.position_ned_m.allFinite() && state.velocity_ned_m_s.allFinite() &&
        state.euler_rad.allFinite() && state.rate_body_rad_s.allFinite())) {
    throw std::invalid_argument("CascadedController::update: NavState is not finite");
  }
  if (!(reference.position_ned_m.allFinite() && reference.velocity_ned_m_s.allFinite() &&
        std::isfinite(reference.psi_rad) && std::isfinite(reference.psi_rate_rad_s))) {
    throw std::invalid_argument("CascadedController::update: Reference is not finite");
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("CascadedController::update: dt_s must be finite and > 0");
  }
  if (params_.acceleration_feedforward && !reference.acceleration_ned_m_s2.allFinite()) {
    throw std::invalid_argument("CascadedController::update: Reference acceleration is not finite");
  }

  const double phi = state.euler_rad(math::kPhi);
  const double theta = state.euler_rad(math::kTheta);
  const double psi = state.euler_rad(math::kPsi);
  const Eigen::Vector3d euler_rate = math::euler_rate_matrix(phi, theta) * state.rate_body_rad_s;
  const Eigen::Vector3d pos_err = state.position_ned_m - reference.position_ned_m;
  // The D terms' velocity: the NavState's, or the observer's (docs/control.md, "Flying on the estimate").
  const bool position_valid = state.horizontal_valid && state.altitude_valid;
  const Eigen::Vector3d& velocity = observer_.enabled() && position_valid
                                        ? observer_.update(state.position_ned_m, state.velocity_ned_m_s, dt_s)
                                        : state.velocity_ned_m_s;
  const Eigen::Vector3d vel_err = velocity - reference.velocity_ned_m_s;
  const bool feedforward = params_.acceleration_feedforward;
  const Eigen::Vector3d& a_ref = reference.acceleration_ned_m_s2;

  ControllerOutput out;

  // Altitude (4-9) with Table 4-1's positive gains in height h = -z: e_h = -(z - z_d).
  // Vehicle below the target (z > z_d) gives e_h < 0 and r1 > 0: more thrust.
  // An invalid height is not flown on: the hover thrust (r1 = 0 in (4-10)), the loop's state kept.
  out.r1_N = state.altitude_valid ? z_.update(-pos_err(2), -vel_err(2), dt_s, last_input_saturation_[kU1]) : 0.0;
  // z_dd = -r1 / m from (4-10) in (3-31): the reference's z_dd needs r1 = -m z_dd, and an
  // acceleration d_d the thrust model does not explain is cancelled by r1 = +m d_d.
  const bool dff = params_.disturbance_feedforward && observer_.enabled() && position_valid;
  const Eigen::Vector3d& d_obs = observer_.disturbance_ned_m_s2();
  if ((feedforward || dff) && state.altitude_valid) {
    double r1 = out.r1_N;
    if (feedforward) r1 -= params_.mass_kg * a_ref(2);
    if (dff) r1 += params_.mass_kg * d_obs(2);
    out.r1_N = std::clamp(r1, z_.params().output_min, z_.params().output_max);
  }
  const double cos_tilt = std::max(std::cos(phi) * std::cos(theta), params_.min_cos_tilt);
  const double weight_N = params_.mass_kg * params_.gravity_m_s2;
  out.U(kU1) = (out.r1_N + weight_N) / cos_tilt;  // (4-10), floored denominator

  // Horizontal position (4-5), (4-6): U_x, U_y are small-angle tilt commands with
  // a_north = -g U_x and a_east = g U_y.
  // An invalid horizontal position is not flown on: level attitude (U_x = U_y = 0).
  out.u_x = state.horizontal_valid ? x_.update(pos_err(0), vel_err(0), dt_s) : 0.0;
  out.u_y = state.horizontal_valid ? y_.update(pos_err(1), vel_err(1), dt_s) : 0.0;
  if (feedforward && state.horizontal_valid) {  // a_n = -g U_x, a_e = g U_y
    out.u_x -= a_ref(0) / params_.gravity_m_s2;
    out.u_y += a_ref(1) / params_.gravity_m_s2;
  }
  if (dff && state.horizontal_valid) {  // the same maps: U_x = d_n / g, U_y = -d_e / g cancel d
    out.u_x += d_obs(0) / params_.gravity_m_s2;
    out.u_y -= d_obs(1) / params_.gravity_m_s2;
  }
  // (4-7), (4-8) corrected (the thesis has both sine terms with the wrong sign):
  // a_n = -g (theta cos psi + phi sin psi), a_e = -g (theta sin psi - phi cos psi).
  const double c_psi = std::cos(psi);
  const double s_psi = std::sin(psi);
  double theta_d = c_psi * out.u_x - s_psi * out.u_y;
  double phi_d = s_psi * out.u_x + c_psi * out.u_y;
  const double tilt = std::hypot(phi_d, theta_d);
  if (tilt > params_.tilt_limit_rad) {  // keep the direction, shorten the vector
    phi_d *= params_.tilt_limit_rad / tilt;
    theta_d *= params_.tilt_limit_rad / tilt;
  }
  out.phi_d = phi_d;
  out.theta_d = theta_d;
  out.psi_d = reference.psi_rad;

  // Attitude (4-3), (4-4), (4-2) on the angle error and the Euler-rate error (3-2).
  double phi_d_rate = 0.0, theta_d_rate = 0.0;
  if (have_last_attitude_cmd_) {
    phi_d_rate = (phi_d - last_phi_d_) / dt_s;
    theta_d_rate = (theta_d - last_theta_d_) / dt_s;
  }
  last_phi_d_ = phi_d;
  last_theta_d_ = theta_d;
  have_last_attitude_cmd_ = true;
  out.U(kU2) = roll_.update(phi - phi_d, euler_rate(math::kPhi) - phi_d_rate, dt_s,
                            last_input_saturation_[kU2]);
  out.U(kU3) = pitch_.update(theta - theta_d, euler_rate(math::kTheta) - theta_d_rate, dt_s,
                             last_input_saturation_[kU3]);
  out.U(kU4) = yaw_.update(math::wrap_pi(psi - reference.psi_rad),
                           euler_rate(math::kPsi) - reference.psi_rate_rad_s, dt_s,
                           last_input_saturation_[kU4]);

  const MixerResult mixed = mixer_.mix(out.U);
  out.U_achieved = mixed.U_achieved;
  out.rotor_speed_cmd_rad_s = mixed.rotor_speed_cmd_rad_s;
  out.saturated = mixed.saturated;
  out.input_saturation = mixed.input_saturation;
  last_input_saturation_ = mixed.input_saturation;
  // The thrust the rotors are asked for now drives the observer's prediction to the next tick.
  if (observer_.enabled()) observer_.set_thrust(out.U_achieved(kU1), state.euler_rad);
  return out;
}

void CascadedController::reset() {
  x_.reset();
  y_.reset();
  z_.reset();
  roll_.reset();
  pitch_.reset();
  yaw_.reset();
  observer_.reset();
  last_input_saturation_.fill(Saturation::kNone);
  have_last_attitude_cmd_ = false;
}

const Pid& CascadedController::pid(Loop loop) const {
  switch (loop) {
    case Loop::kX: return x_;
    case Loop::kY: return y_;
    case Loop::kZ: return z_;
    case Loop::kRoll: return roll_;
    case Loop::kPitch: return pitch_;
    case Loop::kYaw: return yaw_;
  }
  return x_;  // unreachable for a valid enum
}

}  // namespace quadnav::control
