#pragma once
// DC gear motor (3-38, 3-39), its steady state and linearisation (3-40, 3-41), and the motor
// inversion (3-44): inputs U1..U4 -> Omega_i^2 -> voltages. The motor constants are our choice
// (docs/model.md, "Parameters"). Omega_m = r Omega is the motor-side speed, Omega the rotor's.

#include <array>
#include <limits>

#include <Eigen/Core>

#include "quadnav/vehicle/params.hpp"

namespace quadnav::vehicle {

/// Motor constants derived from VehicleParams once, for the inner loop.
struct MotorCoefficients {
  double inv_tau_1_s{0.0};          // 1 / tau (3-39)
  double load_1_rad{0.0};           // d / (eta r^3 J_t)
  double input_gain_rad_s2_V{0.0};  // 1 / (k_m tau)
  double gear_ratio{1.0};           // r
  double voltage_max_V{0.0};        // u_max
};
[[nodiscard]] MotorCoefficients motor_coefficients(const VehicleParams& params);

/// (3-38) rotor side with precomputed coefficients (identical to the params overload).
[[nodiscard]] double rotor_acceleration_rad_s2(const MotorCoefficients& coefficients,
                                               double rotor_speed_rad_s, double voltage_V);

/// Voltage actually applied: u clamped to [0, u_max] (NaN is not accepted; see dynamics.hpp).
[[nodiscard]] double clamp_motor_voltage(const VehicleParams& params, double voltage_V);

/// (3-38): dOmega_m/dt = -Omega_m/tau - d/(eta r^3 J_t) Omega_m |Omega_m| + u/(k_m tau), motor side,
/// with u clamped to [0, u_max]. (|Omega_m| keeps the load opposing the motion.)
[[nodiscard]] double motor_acceleration_rad_s2(const VehicleParams& params,
                                               double motor_speed_rad_s, double voltage_V);

/// The same, rotor side: dOmega/dt = (3-38)(r Omega) / r.
[[nodiscard]] double rotor_acceleration_rad_s2(const VehicleParams& params,
                                               double rotor_speed_rad_s, double voltage_V);

/// Exact steady state of (3-38): u = k_m tau (Omega_m/tau + d Omega_m^2 / (eta r^3 J_t)), with
/// Omega_m = r Omega. Not clamped: the result may exceed u_max (check it, or use motor_inversion).
[[nodiscard]] double motor_voltage_for_rotor_speed(const VehicleParams& params,
                                                   double rotor_speed_rad_s);

/// Rotor speed at which (3-38) is at rest for voltage u (clamped to [0, u_max]): the positive
/// root of d/(eta r^3 J_t) Omega_m^2 + Omega_m/tau - u/(k_m tau) = 0, divided by r.
[[nodiscard]] double rotor_speed_steady_state(const VehicleParams& params, double voltage_V);

/// Largest steady rotor speed, rotor_speed_steady_state(u_max).
[[nodiscard]] double max_rotor_speed_rad_s(const VehicleParams& params);

/// (3-41), the thesis's linearisation of (3-38) about the operating point Omega_0 (rotor side;
/// both are converted to the motor side, Omega_m = r Omega, as (3-41) requires). Not clamped.
[[nodiscard]] double motor_voltage_linearised(const VehicleParams& params,
                                             double rotor_speed_rad_s,
                                             double operating_point_rad_s);

/// Inverse of (3-37) (the matrix of (3-44) with 1/(4d) in the U4 column): Omega_i^2 from
/// U = [U1 N, U2 N, U3 N, U4 N m]. Entries may be negative (infeasible requests).
[[nodiscard]] Eigen::Vector4d rotor_speeds_squared_from_inputs(const VehicleParams& params,
                                                               const Eigen::Vector4d& inputs_U);

enum class VoltageLaw {
  kExactSteadyState,  // motor_voltage_for_rotor_speed
  kLinearised,        // (3-41) about an operating point, as (3-44) does
};

struct MotorInversion {
  Eigen::Vector4d rotor_speed_sq_rad2_s2{0.0, 0.0, 0.0, 0.0};  // (3-44) inner, before clamping
  Eigen::Vector4d rotor_speed_rad_s{0.0, 0.0, 0.0, 0.0};       // sqrt(max(Omega^2, 0))
  Eigen::Vector4d voltage_V{0.0, 0.0, 0.0, 0.0};               // clamped to [0, u_max]
  // Motor i saturated: its Omega_i^2 request was negative (clamped to 0), or its voltage was
  // outside [0, u_max] (clamped). U is then not achieved.
  std::array<bool, 4> saturated{false, false, false, false};
  [[nodiscard]] bool any_saturated() const {
    return saturated[0] || saturated[1] || saturated[2] || saturated[3];
  }
};

/// (3-44), corrected: U1..U4 -> Omega_i^2 -> voltages. operating_point_rad_s is Omega_0 for
/// kLinearised (NaN: Omega_H); it is ignored by kExactSteadyState. Does not allocate.
[[nodiscard]] MotorInversion motor_inversion(
    const VehicleParams& params, const Eigen::Vector4d& inputs_U,
    VoltageLaw law = VoltageLaw::kExactSteadyState,
    double operating_point_rad_s = std::numeric_limits<double>::quiet_NaN());

}  // namespace quadnav::vehicle
