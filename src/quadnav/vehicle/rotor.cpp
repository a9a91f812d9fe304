#include "quadnav/vehicle/rotor.hpp"

#include <cassert>
#include <cmath>

#include "quadnav/vehicle/rotor_kernel.hpp"

namespace quadnav::vehicle {

RotorCoefficients rotor_coefficients(const VehicleParams& p) {
  RotorCoefficients c;
  const double theta0 = p.blade_pitch_rad, theta_tw = p.blade_twist_rad;
  const double a = p.lift_slope_per_rad;
  c.radius_m = p.rotor_radius_m;
  c.sigma_a_rho_area = p.solidity() * a * p.air_density_kg_m3 * p.disk_area_m2();
  c.blade = theta0 / 6.0 - theta_tw / 8.0;
  c.thrust_mu = theta0 / 4.0 - theta_tw / 8.0;
  c.hub_cd = p.blade_drag_coefficient / (4.0 * a);
  c.hub_lambda = 0.25 * (theta0 - 0.5 * theta_tw);
  c.torque_cd = p.blade_drag_coefficient / (8.0 * a);
  if (p.inflow == InflowModel::kHoverWeight) {
    c.inflow_weight_N = p.weight_per_rotor_N();
  } else {
    c.inflow_b_N_s2 = p.thrust_factor_N_s2;
  }
  c.inv_two_rho_area = 1.0 / (2.0 * p.air_density_kg_m3 * p.disk_area_m2());
  c.ground_effect = p.ground_effect;
  c.ground_min_height_m = p.ground_effect_min_height_ratio * p.rotor_radius_m;
  c.inv_fade_speed_s_rad = 1.0 / p.rotor_fade_speed_rad_s;
  return c;
}

double induced_velocity_m_s(const VehicleParams& params, double rotor_speed_rad_s,
                            double horizontal_speed_sq_m2_s2) {
  const RotorCoefficients c = rotor_coefficients(params);
  return detail::induced_velocity(
      c.inflow_weight_N + c.inflow_b_N_s2 * rotor_speed_rad_s * rotor_speed_rad_s,
      c.inv_two_rho_area, horizontal_speed_sq_m2_s2);
}

double rotor_fade_factor(const VehicleParams& params, double rotor_speed_rad_s) {
  return detail::fade(rotor_speed_rad_s, 1.0 / params.rotor_fade_speed_rad_s);
}

RotorLoads rotor_loads(const VehicleParams& params, double rotor_speed_rad_s,
                       const Eigen::Vector3d& hub_velocity_air_body_m_s,
                       double height_above_floor_m) {
  return rotor_loads(rotor_coefficients(params), rotor_speed_rad_s, hub_velocity_air_body_m_s,
                     height_above_floor_m);
}

RotorLoads rotor_loads(const RotorCoefficients& c, double rotor_speed_rad_s,
                       const Eigen::Vector3d& hub_velocity_air_body_m_s,
                       double height_above_floor_m) {
  assert(!std::isnan(height_above_floor_m));
  const double u_h = hub_velocity_air_body_m_s.x();
  const double v_h = hub_velocity_air_body_m_s.y();
  const double w_h = hub_velocity_air_body_m_s.z();
  const detail::RotorInflow<double> in =
      detail::rotor_inflow(c, rotor_speed_rad_s, u_h, v_h, height_above_floor_m);
  const detail::RotorKernelLoads<double> k = detail::rotor_loads_from_inflow(c, in, u_h, v_h, w_h);
  RotorLoads loads;
  loads.thrust_N = k.thrust_N;
  loads.hub_force_u_N = k.hub_force_u_N;
  loads.hub_force_v_N = k.hub_force_v_N;
  loads.drag_torque_N_m = k.drag_torque_N_m;
  loads.rolling_moment_u_N_m = k.rolling_moment_u_N_m;
  loads.rolling_moment_v_N_m = k.rolling_moment_v_N_m;
  loads.induced_velocity_m_s = in.induced_velocity_m_s;
  loads.induced_velocity_change_m_s = in.induced_velocity_change_m_s;
  if (in.tip_speed_m_s > 0.0) {
    const double inv_x = 1.0 / in.tip_speed_m_s;
    loads.advance_ratio = std::sqrt(in.vh_sq_m2_s2) * inv_x;
    loads.inflow_ratio = k.net_inflow_m_s * inv_x;
  }
  return loads;
}

FourRotorLoads four_rotor_loads(const RotorCoefficients& c, const Eigen::Array4d& rotor_speed_rad_s,
                                const Eigen::Array4d& hub_u_m_s, const Eigen::Array4d& hub_v_m_s,
                                const Eigen::Array4d& hub_w_m_s,
                                const Eigen::Array4d& height_above_floor_m) {
  assert(!height_above_floor_m.isNaN().any());
  const detail::RotorInflow<Eigen::Array4d> in =
      detail::rotor_inflow(c, rotor_speed_rad_s, hub_u_m_s, hub_v_m_s, height_above_floor_m);
  const detail::RotorKernelLoads<Eigen::Array4d> k =
      detail::rotor_loads_from_inflow(c, in, hub_u_m_s, hub_v_m_s, hub_w_m_s);
  FourRotorLoads loads;
  loads.thrust_N = k.thrust_N;
  loads.hub_force_u_N = k.hub_force_u_N;
  loads.hub_force_v_N = k.hub_force_v_N;
  loads.drag_torque_N_m = k.drag_torque_N_m;
  loads.rolling_moment_u_N_m = k.rolling_moment_u_N_m;
  loads.rolling_moment_v_N_m = k.rolling_moment_v_N_m;
  return loads;
}

}  // namespace quadnav::vehicle
