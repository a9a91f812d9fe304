#include "quadnav/vehicle/motor.hpp"

#include <cassert>
#include <cmath>

#include "quadnav/math/rotor_map.hpp"

namespace quadnav::vehicle {
namespace {

// d / (eta r^3 J_t), the load coefficient of (3-38) [1/rad].
double load_coefficient(const VehicleParams& p) {
  const double r = p.gear_ratio;
  return p.drag_factor_N_m_s2 / (p.motor_efficiency * r * r * r * p.motor_total_inertia_kg_m2());
}

double clamp(double voltage_V, double voltage_max_V) {
  assert(!std::isnan(voltage_V));
  if (voltage_V < 0.0) return 0.0;
  if (voltage_V > voltage_max_V) return voltage_max_V;
  return voltage_V;
}

}  // namespace

MotorCoefficients motor_coefficients(const VehicleParams& params) {
  MotorCoefficients c;
  const double tau = params.motor_time_constant_s();
  c.inv_tau_1_s = 1.0 / tau;
  c.load_1_rad = load_coefficient(params);
  c.input_gain_rad_s2_V = 1.0 / (params.motor_torque_constant_N_m_A * tau);
  c.gear_ratio = params.gear_ratio;
  c.voltage_max_V = params.motor_voltage_max_V;
  return c;
}

double rotor_acceleration_rad_s2(const MotorCoefficients& c, double rotor_speed_rad_s,
                                 double voltage_V) {
  const double wm = c.gear_ratio * rotor_speed_rad_s;
  const double u = clamp(voltage_V, c.voltage_max_V);
  // (3-38), divided by r to give the rotor side.
  return (-wm * c.inv_tau_1_s - c.load_1_rad * wm * std::abs(wm) + u * c.input_gain_rad_s2_V) /
         c.gear_ratio;
}

double clamp_motor_voltage(const VehicleParams& params, double voltage_V) {
  return clamp(voltage_V, params.motor_voltage_max_V);
}

double motor_acceleration_rad_s2(const VehicleParams& params, double motor_speed_rad_s,
                                 double voltage_V) {
  const double tau = params.motor_time_constant_s();
  const double u = clamp_motor_voltage(params, voltage_V);
  return -motor_speed_rad_s / tau -
         load_coefficient(params) * motor_speed_rad_s * std::abs(motor_speed_rad_s) +
         u / (params.motor_torque_constant_N_m_A * tau);  // (3-38)
}

double rotor_acceleration_rad_s2(const VehicleParams& params, double rotor_speed_rad_s,
                                 double voltage_V) {
  const double r = params.gear_ratio;
  return motor_acceleration_rad_s2(params, r * rotor_speed_rad_s, voltage_V) / r;
}

double motor_voltage_for_rotor_speed(const VehicleParams& params, double rotor_speed_rad_s) {
  const double tau = params.motor_time_constant_s();
  const double wm = params.gear_ratio * rotor_speed_rad_s;
  // (3-38) at rest.
  return params.motor_torque_constant_N_m_A * tau *
         (wm / tau + load_coefficient(params) * wm * std::abs(wm));
}

double rotor_speed_steady_state(const VehicleParams& params, double voltage_V) {
  const double tau = params.motor_time_constant_s();
  const double u = clamp_motor_voltage(params, voltage_V);
  const double c = load_coefficient(params);
  const double f = u / (params.motor_torque_constant_N_m_A * tau);
  // Positive root of c x^2 + x/tau - f = 0 in the form without cancellation.
  const double wm = 2.0 * f / (1.0 / tau + std::sqrt(1.0 / (tau * tau) + 4.0 * c * f));
  return wm / params.gear_ratio;
}

double max_rotor_speed_rad_s(const VehicleParams& params) {
  return rotor_speed_steady_state(params, params.motor_voltage_max_V);
}

double motor_voltage_linearised(const VehicleParams& params, double rotor_speed_rad_s,
                                double operating_point_rad_s) {
  const double tau = params.motor_time_constant_s();
  const double c = load_coefficient(params);
  const double wm = params.gear_ratio * rotor_speed_rad_s;
  const double w0 = params.gear_ratio * operating_point_rad_s;
  // (3-41)
  return params.motor_torque_constant_N_m_A * tau * ((1.0 / tau + 2.0 * c * w0) * wm - c * w0 * w0);
}

Eigen::Vector4d rotor_speeds_squared_from_inputs(const VehicleParams& params,
                                                 const Eigen::Vector4d& inputs_U) {
  return math::rotor_speeds_squared_from_inputs(params.thrust_factor_N_s2, params.drag_factor_N_m_s2, inputs_U);  // (3-44)
}

MotorInversion motor_inversion(const VehicleParams& params, const Eigen::Vector4d& inputs_U,
                               VoltageLaw law, double operating_point_rad_s) {
  MotorInversion out;
  out.rotor_speed_sq_rad2_s2 = rotor_speeds_squared_from_inputs(params, inputs_U);
  const double omega0 = std::isnan(operating_point_rad_s) ? params.hover_rotor_speed_rad_s()
                                                          : operating_point_rad_s;
  for (int i = 0; i < 4; ++i) {
    const double sq = out.rotor_speed_sq_rad2_s2(i);
    const bool negative = !(sq >= 0.0);
    const double omega = negative ? 0.0 : std::sqrt(sq);
    out.rotor_speed_rad_s(i) = omega;
    const double u = law == VoltageLaw::kLinearised
                         ? motor_voltage_linearised(params, omega, omega0)
                         : motor_voltage_for_rotor_speed(params, omega);
    const bool out_of_range = !(u >= 0.0 && u <= params.motor_voltage_max_V);
    out.voltage_V(i) = std::isnan(u) ? 0.0 : clamp_motor_voltage(params, u);
    out.saturated[static_cast<std::size_t>(i)] = negative || out_of_range;
  }
  return out;
}

}  // namespace quadnav::vehicle
