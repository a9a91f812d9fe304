#pragma once
// The blade-element kernel behind rotor_loads() (3-6...3-13, 3-22...3-27), written once for one
// rotor (T = double) and for four rotors at once (T = Eigen::Array4d, one lane per rotor, the
// derivative's inner loop). Both instantiations are the same arithmetic, operation for operation,
// so lane i of the four-rotor result equals the one-rotor result bit for bit. Internal to the
// vehicle module (rotor.cpp, dynamics.cpp); the formulas are explained in docs/model.md, "Rotor".
//
// It is split in two so that a caller can issue the inflow (two square roots and a division in a
// row, the longest latency chain of the derivative) first and overlap it with independent work.

#include <cmath>
#include <type_traits>

#include <Eigen/Core>

#include "quadnav/vehicle/rotor.hpp"

namespace quadnav::vehicle::detail {

// The only places where the two scalar types differ.
inline double root(double x) { return std::sqrt(x); }
inline Eigen::Array4d root(const Eigen::Array4d& x) { return x.sqrt(); }
inline double pick(bool condition, double if_true, double if_false) {
  return condition ? if_true : if_false;
}
template <typename Condition>
Eigen::Array4d pick(const Eigen::DenseBase<Condition>& condition, const Eigen::Array4d& if_true,
                    const Eigen::Array4d& if_false) {
  return condition.select(if_true, if_false);
}
// t clamped to [0, 1] (NaN stays NaN in the scalar version).
inline double clamp01(double t) { return t >= 1.0 ? 1.0 : (t <= 0.0 ? 0.0 : t); }
inline Eigen::Array4d clamp01(const Eigen::Array4d& t) { return t.max(0.0).min(1.0); }
template <typename T>
T constant(double value) {
  if constexpr (std::is_same_v<T, double>) {
    return value;
  } else {
    return T::Constant(value);
  }
}

/// Nomenclature v_i for the rotor weight W: v_i^2 = -V^2/2 + sqrt(V^4/4 + c^2), c = W/(2 rho A),
/// written without cancellation; 0 where the denominator is 0 (no weight and no speed).
template <typename T>
T induced_velocity(const T& weight_N, double inv_two_rho_area, const T& vh_sq) {
  const T c = weight_N * inv_two_rho_area;
  const T half_v2 = 0.5 * vh_sq;
  const T denominator = half_v2 + root(half_v2 * half_v2 + c * c);
  return pick(denominator > 0.0, T(root(c * c / denominator)), constant<T>(0.0));
}

/// C1 smoothstep of Omega / fade speed: exactly 0 at Omega <= 0 and exactly 1 from the fade speed.
template <typename T>
T fade(const T& rotor_speed_rad_s, double inv_fade_speed) {
  const T t = clamp01(T(rotor_speed_rad_s * inv_fade_speed));
  return t * t * (3.0 - 2.0 * t);
}

template <typename T>
struct RotorInflow {
  T rotor_speed_rad_s;               // Omega, negative speeds as 0
  T tip_speed_m_s;                   // x = Omega R
  T vh_sq_m2_s2;                     // V_h^2
  T induced_velocity_m_s;            // v_i
  T induced_velocity_change_m_s;     // dv_i (3-23), 0 out of ground effect
};

/// The inflow of a rotor at speed Omega whose hub moves at (u_h, v_h, .) relative to the air, at
/// height z above the floor (used with the ground effect only).
template <typename T>
RotorInflow<T> rotor_inflow(const RotorCoefficients& c, const T& rotor_speed_rad_s, const T& u_h,
                            const T& v_h, const T& height_above_floor_m) {
  RotorInflow<T> in;
  in.rotor_speed_rad_s = pick(rotor_speed_rad_s > 0.0, rotor_speed_rad_s, constant<T>(0.0));
  const T& omega = in.rotor_speed_rad_s;
  in.tip_speed_m_s = omega * c.radius_m;
  in.vh_sq_m2_s2 = u_h * u_h + v_h * v_h;
  in.induced_velocity_m_s = induced_velocity(
      T(c.inflow_weight_N + c.inflow_b_N_s2 * omega * omega), c.inv_two_rho_area, in.vh_sq_m2_s2);
  in.induced_velocity_change_m_s = constant<T>(0.0);
  if (c.ground_effect) {
    // (3-23) with a floor on z/R so that it stays finite at (and below) the floor.
    const T z = pick(height_above_floor_m > c.ground_min_height_m, height_above_floor_m,
                     constant<T>(c.ground_min_height_m));
    const T kz = c.radius_m / (4.0 * z);
    in.induced_velocity_change_m_s = in.induced_velocity_m_s * kz * kz;
  }
  return in;
}

template <typename T>
struct RotorKernelLoads {
  T thrust_N, hub_force_u_N, hub_force_v_N, drag_torque_N_m, rolling_moment_u_N_m,
      rolling_moment_v_N_m;
  T net_inflow_m_s;  // lambda Omega R
};

/// The loads for that inflow; (u_h, v_h, w_h) as given to rotor_inflow.
template <typename T>
RotorKernelLoads<T> rotor_loads_from_inflow(const RotorCoefficients& c, const RotorInflow<T>& in,
                                            const T& u_h, const T& v_h, const T& w_h) {
  const double radius = c.radius_m;
  const T& x = in.tip_speed_m_s;
  const T& vh_sq = in.vh_sq_m2_s2;
  RotorKernelLoads<T> k;
  // Net inflow velocity through the disk, lambda * Omega R: the induced flow is downward (+z),
  // a hub moving down (w_h > 0) sees less of it, as in (3-25).
  const T nu = in.induced_velocity_m_s - in.induced_velocity_change_m_s - w_h;
  k.net_inflow_m_s = nu;

  // Every coefficient C / (sigma a) below is multiplied by (Omega R)^2 (and R for moments), so
  // that mu = V_h / (Omega R) and lambda = nu / (Omega R) need no division by Omega.
  const T s = fade(in.rotor_speed_rad_s, c.inv_fade_speed_s_rad) * c.sigma_a_rho_area;
  // (3-6), (3-7); with ground effect this is (3-26), (3-27).
  k.thrust_N = s * (c.blade * x * x + c.thrust_mu * vh_sq - 0.25 * nu * x);
  // (3-8), (3-9), resolved along the hub's horizontal velocity.
  const T hub = s * (c.hub_cd * x + c.hub_lambda * nu);
  k.hub_force_u_N = hub * u_h;
  k.hub_force_v_N = hub * v_h;
  // (3-10), (3-11).
  k.drag_torque_N_m =
      s * radius * (c.torque_cd * (x * x + vh_sq) + nu * (c.blade * x - 0.25 * nu));
  // (3-12), (3-13), resolved along the hub's horizontal velocity.
  const T roll = s * radius * (c.blade * x - 0.125 * nu);
  k.rolling_moment_u_N_m = roll * u_h;
  k.rolling_moment_v_N_m = roll * v_h;
  return k;
}

}  // namespace quadnav::vehicle::detail
