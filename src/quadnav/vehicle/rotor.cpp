#include "quadnav/vehicle/rotor.hpp"

#include <cassert>
#include <cmath>

namespace quadnav::vehicle {
namespace {

// Nomenclature v_i for the rotor weight w_N: v_i^2 = -V^2/2 + sqrt(V^4/4 + c^2), c = W/(2 rho A),
// written without cancellation.
double induced_velocity(double weight_N, double inv_two_rho_area, double vh_sq) {
  const double c = weight_N * inv_two_rho_area;
  const double half_v2 = 0.5 * vh_sq;
  const double denominator = half_v2 + std::sqrt(half_v2 * half_v2 + c * c);
  if (!(denominator > 0.0)) return 0.0;
  return std::sqrt(c * c / denominator);
}

double fade(double rotor_speed_rad_s, double inv_fade_speed) {
  const double t = rotor_speed_rad_s * inv_fade_speed;
  if (t >= 1.0) return 1.0;
  if (t <= 0.0) return 0.0;
  return t * t * (3.0 - 2.0 * t);  // C1 smoothstep
}

}  // namespace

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
  return induced_velocity(
      c.inflow_weight_N + c.inflow_b_N_s2 * rotor_speed_rad_s * rotor_speed_rad_s,
      c.inv_two_rho_area, horizontal_speed_sq_m2_s2);
}

double rotor_fade_factor(const VehicleParams& params, double rotor_speed_rad_s) {
  return fade(rotor_speed_rad_s, 1.0 / params.rotor_fade_speed_rad_s);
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
  const double omega = rotor_speed_rad_s > 0.0 ? rotor_speed_rad_s : 0.0;
  const double radius = c.radius_m;
  const double x = omega * radius;  // tip speed Omega R
  const double u_h = hub_velocity_air_body_m_s.x();
  const double v_h = hub_velocity_air_body_m_s.y();
  const double w_h = hub_velocity_air_body_m_s.z();
  const double vh_sq = u_h * u_h + v_h * v_h;

  RotorLoads loads;
  loads.induced_velocity_m_s = induced_velocity(
      c.inflow_weight_N + c.inflow_b_N_s2 * omega * omega, c.inv_two_rho_area, vh_sq);
  if (c.ground_effect) {
    // (3-23) with a floor on z/R so that it stays finite at (and below) the floor.
    const double z = height_above_floor_m > c.ground_min_height_m ? height_above_floor_m
                                                                   : c.ground_min_height_m;
    const double k = radius / (4.0 * z);
    loads.induced_velocity_change_m_s = loads.induced_velocity_m_s * k * k;
  }
  // Net inflow velocity through the disk, lambda * Omega R: the induced flow is downward (+z),
  // a hub moving down (w_h > 0) sees less of it, as in (3-25).
  const double nu = loads.induced_velocity_m_s - loads.induced_velocity_change_m_s - w_h;

  // Every coefficient C / (sigma a) below is multiplied by (Omega R)^2 (and R for moments), so
  // that mu = V_h / (Omega R) and lambda = nu / (Omega R) need no division by Omega.
  const double s = fade(omega, c.inv_fade_speed_s_rad) * c.sigma_a_rho_area;
  // (3-6), (3-7); with ground effect this is (3-26), (3-27).
  loads.thrust_N = s * (c.blade * x * x + c.thrust_mu * vh_sq - 0.25 * nu * x);
  // (3-8), (3-9), resolved along the hub's horizontal velocity.
  const double hub = s * (c.hub_cd * x + c.hub_lambda * nu);
  loads.hub_force_u_N = hub * u_h;
  loads.hub_force_v_N = hub * v_h;
  // (3-10), (3-11).
  loads.drag_torque_N_m = s * radius * (c.torque_cd * (x * x + vh_sq) + nu * (c.blade * x - 0.25 * nu));
  // (3-12), (3-13), resolved along the hub's horizontal velocity.
  const double roll = s * radius * (c.blade * x - 0.125 * nu);
  loads.rolling_moment_u_N_m = roll * u_h;
  loads.rolling_moment_v_N_m = roll * v_h;

  if (x > 0.0) {
    const double inv_x = 1.0 / x;
    loads.advance_ratio = std::sqrt(vh_sq) * inv_x;
    loads.inflow_ratio = nu * inv_x;
  }
  return loads;
}

}  // namespace quadnav::vehicle
