#pragma once
// Blade-element aerodynamics of one rigid rotor (3-6...3-13), with the inflow of the nomenclature
// and the optional ground effect (3-22...3-27). See docs/model.md, "Rotor".

#include <limits>

#include <Eigen/Core>

#include "quadnav/vehicle/params.hpp"

namespace quadnav::vehicle {

/// Loads of one rotor, in the thesis's quantities. Horizontal vectors (H, M_R) point along the
/// hub's horizontal velocity relative to the air; (_u, _v) are their body x and y components.
/// What the body feels (dynamics.cpp): force (-H_u, -H_v, -T) at the hub, moment s_i (M_R_u, M_R_v, 0)
/// and yaw -s_i M_Q, with s_i the spin sign (+1 for rotors 1 and 3).
struct RotorLoads {
  double thrust_N{0.0};              // T (3-6), along -z_body
  double hub_force_u_N{0.0};         // H_u (3-8): the body feels -H_u along x_body
  double hub_force_v_N{0.0};         // H_v
  double drag_torque_N_m{0.0};       // M_Q (3-10), opposing the spin
  double rolling_moment_u_N_m{0.0};  // M_R_u (3-12), before the spin sign
  double rolling_moment_v_N_m{0.0};  // M_R_v
  // Diagnostics (logged; not needed by the dynamics).
  double advance_ratio{0.0};               // mu = V_h / (Omega R)
  double inflow_ratio{0.0};                // lambda = (v_i - dv_i - w_hub) / (Omega R)
  double induced_velocity_m_s{0.0};        // v_i (nomenclature / InflowModel)
  double induced_velocity_change_m_s{0.0}; // dv_i (3-23), 0 out of ground effect
};

/// Rotor constants derived from VehicleParams once, for the inner loop (rotor_loads overload).
struct RotorCoefficients {
  double radius_m{0.0};
  double sigma_a_rho_area{0.0};   // sigma a rho A [kg/m]
  double blade{0.0};              // theta_0 / 6 - theta_tw / 8
  double thrust_mu{0.0};          // theta_0 / 4 - theta_tw / 8 (the mu^2 term of 3-7)
  double hub_cd{0.0};             // C_d / (4 a)
  double hub_lambda{0.0};         // (theta_0 - theta_tw / 2) / 4
  double torque_cd{0.0};          // C_d / (8 a)
  double inflow_weight_N{0.0};    // W_prop (kHoverWeight) or 0
  double inflow_b_N_s2{0.0};      // b (kNominalThrust) or 0
  double inv_two_rho_area{0.0};   // 1 / (2 rho A)
  bool ground_effect{false};
  double ground_min_height_m{0.0};
  double inv_fade_speed_s_rad{0.0};
};
[[nodiscard]] RotorCoefficients rotor_coefficients(const VehicleParams& params);

/// The loads of the four rotors at once, one lane per rotor (what the derivative needs; no
/// diagnostics). Lane i is bit for bit the RotorLoads of rotor_loads() for the same inputs.
struct FourRotorLoads {
  Eigen::Array4d thrust_N{Eigen::Array4d::Zero()};
  Eigen::Array4d hub_force_u_N{Eigen::Array4d::Zero()};
  Eigen::Array4d hub_force_v_N{Eigen::Array4d::Zero()};
  Eigen::Array4d drag_torque_N_m{Eigen::Array4d::Zero()};
  Eigen::Array4d rolling_moment_u_N_m{Eigen::Array4d::Zero()};
  Eigen::Array4d rolling_moment_v_N_m{Eigen::Array4d::Zero()};
};

/// Loads of one rotor spinning at rotor_speed_rad_s (rotor side, >= 0) whose hub moves at
/// hub_velocity_air_body_m_s relative to the air, in body axes (w down positive). The rotor's
/// height above the floor [m] is used when params.ground_effect is set. Negative speeds are treated
/// as 0. Loads fade smoothly (C1) to 0 below params.rotor_fade_speed_rad_s; no division by Omega.
/// Does not allocate; does not validate params (call params.validate() once).
[[nodiscard]] RotorLoads rotor_loads(
    const VehicleParams& params, double rotor_speed_rad_s,
    const Eigen::Vector3d& hub_velocity_air_body_m_s,
    double height_above_floor_m = std::numeric_limits<double>::infinity());

/// The same with precomputed coefficients (identical results).
[[nodiscard]] RotorLoads rotor_loads(
    const RotorCoefficients& coefficients, double rotor_speed_rad_s,
    const Eigen::Vector3d& hub_velocity_air_body_m_s,
    double height_above_floor_m = std::numeric_limits<double>::infinity());

/// rotor_loads() for four rotors in one pass (the simulator's inner loop): lane i holds rotor i's
/// speed, hub velocity components relative to the air (body axes) and height above the floor.
[[nodiscard]] FourRotorLoads four_rotor_loads(const RotorCoefficients& coefficients,
                                              const Eigen::Array4d& rotor_speed_rad_s,
                                              const Eigen::Array4d& hub_u_m_s,
                                              const Eigen::Array4d& hub_v_m_s,
                                              const Eigen::Array4d& hub_w_m_s,
                                              const Eigen::Array4d& height_above_floor_m);

/// Induced velocity of the nomenclature, v_i = sqrt(-V^2/2 + sqrt((V^2/2)^2 + (W/(2 rho A))^2)),
/// with W = W_prop (kHoverWeight) or b Omega^2 (kNominalThrust); V the hub's horizontal speed.
[[nodiscard]] double induced_velocity_m_s(const VehicleParams& params, double rotor_speed_rad_s,
                                          double horizontal_speed_sq_m2_s2);

/// Smooth factor in [0, 1]: 0 at Omega = 0, 1 from Omega >= fade speed (C1 smoothstep).
[[nodiscard]] double rotor_fade_factor(const VehicleParams& params, double rotor_speed_rad_s);

}  // namespace quadnav::vehicle
