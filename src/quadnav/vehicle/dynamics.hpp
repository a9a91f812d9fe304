#pragma once
// Rigid-body dynamics of the quadrotor in NED / FRD: the complete model (3-15...3-21, corrected)
// and the simplified one (3-29...3-37, corrected), both driven through the DC motors (3-38) by
// motor voltages, and a fixed-step RK4 integrator. See docs/model.md.
//
// Geometry (docs/conventions.md): rotor 1 front (+x, l), 2 right (+y), 3 rear, 4 left, hubs at
// z_body = -h. Rotors 1, 3 spin with angular velocity along +z_body (clockwise seen from above),
// 2, 4 along -z_body: spin sign s_i = +1, -1, +1, -1.

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/vehicle/motor.hpp"
#include "quadnav/vehicle/params.hpp"
#include "quadnav/vehicle/rotor.hpp"

namespace quadnav::vehicle {

struct VehicleState {
  Eigen::Vector3d position_ned_m{0, 0, 0};
  Eigen::Vector3d velocity_body_m_s{0, 0, 0};  // u v w
  Eigen::Quaterniond q_ned_body{1, 0, 0, 0};    // attitude (integrated as a quaternion)
  Eigen::Vector3d rate_body_rad_s{0, 0, 0};     // p q r
  Eigen::Vector4d rotor_speed_rad_s{0, 0, 0, 0};  // Omega_1..4, rotor side, >= 0
};

/// Time derivative of a VehicleState.
struct VehicleStateDerivative {
  Eigen::Vector3d position_dot_ned_m_s{0, 0, 0};    // R V (3-4)
  Eigen::Vector3d velocity_dot_body_m_s2{0, 0, 0};  // u_dot v_dot w_dot
  Eigen::Vector4d q_dot{0, 0, 0, 0};                // d/dt (qw, qx, qy, qz)
  Eigen::Vector3d rate_dot_body_rad_s2{0, 0, 0};    // p_dot q_dot r_dot
  Eigen::Vector4d rotor_accel_rad_s2{0, 0, 0, 0};   // dOmega_i/dt, rotor side
};

/// Force and torque about the CoG added to the model's own, in body axes.
struct ExternalWrench {
  Eigen::Vector3d force_body_N{0, 0, 0};
  Eigen::Vector3d torque_body_Nm{0, 0, 0};
};

/// Where the vehicle flies. Room convention (docs/conventions.md): the floor is z_ned = 0.
struct VehicleEnvironment {
  double floor_z_ned_m{0.0};                // floor height (NED z) for the ground effect
  Eigen::Vector3d wind_ned_m_s{0, 0, 0};    // air velocity; the rotors and drag see V - wind
};

/// Index of each element of the flat state vector (to_vector / from_vector).
enum StateIndex : int {
  kPosN = 0, kPosE, kPosD,
  kVelU, kVelV, kVelW,
  kQuatW, kQuatX, kQuatY, kQuatZ,
  kRateP, kRateQ, kRateR,
  kRotor1, kRotor2, kRotor3, kRotor4,
  kStateSize,
};
using StateVector = Eigen::Matrix<double, kStateSize, 1>;

[[nodiscard]] StateVector to_vector(const VehicleState& state);
[[nodiscard]] StateVector to_vector(const VehicleStateDerivative& derivative);
[[nodiscard]] VehicleState from_vector(const StateVector& x);

/// Rotor i (0-based) hub position in body axes: (l,0,-h), (0,l,-h), (-l,0,-h), (0,-l,-h).
[[nodiscard]] Eigen::Vector3d rotor_position_body_m(const VehicleParams& params, int i);
/// Spin sign s_i: +1 for rotors 1, 3 (angular velocity along +z_body), -1 for 2, 4.
[[nodiscard]] constexpr double rotor_spin_sign(int i) { return (i % 2 == 0) ? 1.0 : -1.0; }

/// Euler angles [phi, theta, psi] of the state (for output; the model integrates q).
[[nodiscard]] Eigen::Vector3d euler_rad(const VehicleState& state);

/// Omega_r = -Omega_1 + Omega_2 - Omega_3 + Omega_4 (nomenclature).
[[nodiscard]] double residual_rotor_speed(const Eigen::Vector4d& rotor_speed_rad_s);

/// (3-37), with the U2 typo fixed: U = [b sum O^2, b(-O2^2 + O4^2), b(O1^2 - O3^2),
/// d(-O1^2 + O2^2 - O3^2 + O4^2)].
[[nodiscard]] Eigen::Vector4d inputs_from_rotor_speeds(const VehicleParams& params,
                                                       const Eigen::Vector4d& rotor_speed_rad_s);
/// The left equalities of (3-37): U1 = sum T, U2 = -T2 + T4, U3 = T1 - T3, U4 = sum (-1)^i M_Q,i.
[[nodiscard]] Eigen::Vector4d inputs_from_forces(const Eigen::Vector4d& thrust_N,
                                                 const Eigen::Vector4d& drag_torque_N_m);

/// Translational and rotational accelerations of a state (VehicleModel::complete_accelerations,
/// simplified_accelerations).
struct BodyAccelerations {
  Eigen::Vector3d velocity_dot_body_m_s2{0, 0, 0};
  Eigen::Vector3d rate_dot_body_rad_s2{0, 0, 0};
};

/// The vehicle model: VehicleParams validated once, with everything the inner loop derives from
/// them precomputed (rotor and motor coefficients, hub positions, inertias, drag constants). It is
/// the const model of a Drake-style model/context split, the VehicleState being the context: build
/// one per vehicle (the simulator owns one) and call derivative() and step_rk4() on it. Holds no
/// heap memory; copyable.
class VehicleModel {
 public:
  /// Throws std::invalid_argument (from VehicleParams::validate) naming the first bad field.
  explicit VehicleModel(const VehicleParams& params);

  [[nodiscard]] const VehicleParams& params() const { return params_; }
  [[nodiscard]] const RotorCoefficients& rotor_coefficients() const { return rotor_; }
  [[nodiscard]] const MotorCoefficients& motor_coefficients() const { return motor_; }
  /// Rotor i (0-based) hub position in body axes (rotor_position_body_m() of the params).
  [[nodiscard]] const Eigen::Vector3d& rotor_position_body_m(int i) const;

  /// The state derivative for motor voltages u_1..4 [V] (each clamped to [0, u_max]), with the
  /// model chosen by params.fidelity. Throws std::invalid_argument if a voltage is NaN. No heap
  /// allocation.
  [[nodiscard]] VehicleStateDerivative derivative(const VehicleState& state,
                                                  const Eigen::Vector4d& motor_voltage_V,
                                                  const ExternalWrench& wrench = {},
                                                  const VehicleEnvironment& environment = {}) const;
  /// The same on the flat state vector (StateIndex order); returns the flat derivative.
  [[nodiscard]] StateVector derivative(const StateVector& x, const Eigen::Vector4d& motor_voltage_V,
                                       const ExternalWrench& wrench = {},
                                       const VehicleEnvironment& environment = {}) const;
  /// One classical RK4 step of dt_s with the inputs held; the quaternion is renormalised and the
  /// rotor speeds kept >= 0 after the step. Throws std::invalid_argument for a bad dt_s or a NaN
  /// voltage.
  [[nodiscard]] VehicleState step_rk4(const VehicleState& state,
                                      const Eigen::Vector4d& motor_voltage_V, double dt_s,
                                      const ExternalWrench& wrench = {},
                                      const VehicleEnvironment& environment = {}) const;
  /// Each rotor's loads in the current state, for logging. kSimplified: T = b O^2, M_Q = d O^2,
  /// nothing else. kComplete: rotor_loads() (with the diagnostics) at each hub's own
  /// air-relative velocity V + w x r_i, as the derivative sees them.
  [[nodiscard]] std::array<RotorLoads, 4> rotor_forces(
      const VehicleState& state, const VehicleEnvironment& environment = {}) const;
  /// Accelerations of the complete model (3-15...3-21, corrected) for given rotor loads and
  /// residual-speed rate dOmega_r/dt, and of the simplified one (3-29...3-34, corrected) for given
  /// per-rotor T_i and M_Q,i (U from inputs_from_forces): the structure of the two models with
  /// the same loads, for the tests.
  [[nodiscard]] BodyAccelerations complete_accelerations(
      const VehicleState& state, const std::array<RotorLoads, 4>& loads,
      double residual_rotor_accel_rad_s2, const ExternalWrench& wrench = {},
      const VehicleEnvironment& environment = {}) const;
  [[nodiscard]] BodyAccelerations simplified_accelerations(const VehicleState& state,
                                                           const Eigen::Vector4d& thrust_N,
                                                           const Eigen::Vector4d& drag_torque_N_m,
                                                           const ExternalWrench& wrench = {}) const;

 private:
  struct Unchecked {};
  VehicleModel(const VehicleParams& params, Unchecked);  // after validate()

  // Helpers of dynamics.cpp: a state unpacked into scalars, the hubs' air-relative velocities,
  // the body accelerations as scalars, and the sinks that receive a derivative.
  struct Motion;
  struct Hubs;
  struct Accelerations;
  [[nodiscard]] Motion motion(const StateVector& x, const VehicleEnvironment& environment) const;
  [[nodiscard]] Hubs hubs(const Motion& m, const VehicleEnvironment& environment) const;
  [[nodiscard]] Accelerations complete(const Motion& m, const FourRotorLoads& loads,
                                       double residual_rotor_accel_rad_s2,
                                       const ExternalWrench& wrench) const;
  [[nodiscard]] Accelerations simplified(const Motion& m, const Eigen::Vector4d& thrust_N,
                                         const Eigen::Vector4d& drag_torque_N_m,
                                         const ExternalWrench& wrench) const;
  // The derivative at x for voltages already checked and clamped to [0, u_max], handed element
  // by element to the sink (which stores it, or applies an RK4 stage update with it).
  template <typename Sink>
  void evaluate(const StateVector& x, const Eigen::Array4d& clamped_voltage_V,
                const ExternalWrench& wrench, const VehicleEnvironment& environment,
                Sink& sink) const;
  struct StageSink;
  void rk4_stage(const StateVector& x, const Eigen::Array4d& clamped_voltage_V,
                 const ExternalWrench& wrench, const VehicleEnvironment& environment,
                 StageSink& sink) const;
  [[nodiscard]] Eigen::Array4d clamped_voltages(const Eigen::Vector4d& motor_voltage_V,
                                                const char* caller) const;

  VehicleParams params_;
  RotorCoefficients rotor_;
  MotorCoefficients motor_;
  std::array<Eigen::Vector3d, 4> rotor_position_body_m_;
  Eigen::Array4d rotor_x_m_;  // lanes of rotor_position_body_m_
  Eigen::Array4d rotor_y_m_;
  double rotor_z_m_{0.0};     // -h, the same for the four hubs
  Eigen::Array4d spin_sign_;  // s_i
  Eigen::Vector3d inertia_kg_m2_;      // J_x, J_y, J_z
  Eigen::Vector3d inv_inertia_kg_m2_;  // 1 / J
  double inertia_zy_kg_m2_{0.0};       // J_z - J_y
  double inertia_xz_kg_m2_{0.0};       // J_x - J_z
  double inertia_yx_kg_m2_{0.0};       // J_y - J_x
  double inv_mass_kg_{0.0};            // 1 / m
  Eigen::Vector3d drag_N_s2_m2_;  // 1/2 rho C A along x, y, z body (3-16...3-18)
  double weight_N_{0.0};          // m g
  double motor_load_rotor_{0.0};  // d / (eta r^2 J_t), (3-38) on the rotor side [1/rad]
  double motor_gain_rotor_{0.0};  // 1 / (r k_m tau) [rad/(s^2 V)]
};

}  // namespace quadnav::vehicle
