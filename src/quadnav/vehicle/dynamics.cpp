#include "quadnav/vehicle/dynamics.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/motor.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

Matrix3d rotation_ned_body(const Eigen::Quaterniond& q) {
  // RK4 stages carry slightly non-unit quaternions; use the rotation they represent.
  return q.normalized().toRotationMatrix();
}

Vector3d air_velocity_body(const Matrix3d& R_ned_body, const VehicleState& state,
                           const VehicleEnvironment& environment) {
  return state.velocity_body_m_s - R_ned_body.transpose() * environment.wind_ned_m_s;
}

std::array<RotorLoads, 4> complete_rotor_loads(const VehicleParams& params,
                                               const VehicleState& state,
                                               const Matrix3d& R_ned_body,
                                               const VehicleEnvironment& environment) {
  const RotorCoefficients coefficients = rotor_coefficients(params);
  const Vector3d v_air = air_velocity_body(R_ned_body, state, environment);
  const Vector3d& w = state.rate_body_rad_s;
  std::array<RotorLoads, 4> loads;
  for (int i = 0; i < 4; ++i) {
    const Vector3d r_i = rotor_position_body_m(params, i);
    // Each hub has its own air-relative velocity V + w x r_i (hence its own mu and lambda).
    const Vector3d hub_velocity = v_air + w.cross(r_i);
    const double height = params.ground_effect
                              ? environment.floor_z_ned_m -
                                    (state.position_ned_m.z() + R_ned_body.row(2).dot(r_i))
                              : std::numeric_limits<double>::infinity();
    loads[static_cast<std::size_t>(i)] =
        rotor_loads(coefficients, state.rotor_speed_rad_s(i), hub_velocity, height);
  }
  return loads;
}

BodyAccelerations complete_accelerations_impl(const VehicleParams& params,
                                              const VehicleState& state,
                                              const Matrix3d& R_ned_body,
                                              const std::array<RotorLoads, 4>& loads,
                                              double residual_rotor_accel_rad_s2,
                                              const ExternalWrench& wrench,
                                              const VehicleEnvironment& environment) {
  const Vector3d& V = state.velocity_body_m_s;
  const Vector3d& w = state.rate_body_rad_s;
  const double m = params.mass_kg;

  // Forces in body axes: gravity R^T [0 0 m g] (3-15, corrected), rotors, friction drag.
  Vector3d force = m * params.gravity_m_s2 * R_ned_body.row(2).transpose();
  Vector3d torque = Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    const RotorLoads& L = loads[static_cast<std::size_t>(i)];
    const double s = rotor_spin_sign(i);
    const Vector3d f(-L.hub_force_u_N, -L.hub_force_v_N, -L.thrust_N);  // (3-16...3-18)
    force += f;
    // r_i x f gives l(-T2+T4), l(T1-T3), -h sum H_v, h sum H_u, l(H_u2-H_u4) + l(-H_v1+H_v3).
    torque += rotor_position_body_m(params, i).cross(f);
    // Rolling moment along the hub velocity, signed by the spin; yaw reaction -s_i M_Q = (-1)^i M_Q.
    torque += Vector3d(s * L.rolling_moment_u_N_m, s * L.rolling_moment_v_N_m, -s * L.drag_torque_N_m);
  }
  const Vector3d v_air = air_velocity_body(R_ned_body, state, environment);
  const double half_rho = 0.5 * params.air_density_kg_m3;
  force.x() -= half_rho * params.drag_coefficient_x * params.drag_area_x_m2 * v_air.x() *
               std::abs(v_air.x());
  force.y() -= half_rho * params.drag_coefficient_y * params.drag_area_y_m2 * v_air.y() *
               std::abs(v_air.y());
  force.z() -= half_rho * params.drag_coefficient_z * params.drag_area_z_m2 * v_air.z() *
               std::abs(v_air.z());
  force += wrench.force_body_N;
  torque += wrench.torque_body_Nm;

  // Rotor angular momentum in body axes, h_r = (0, 0, -J_r Omega_r).
  const double jr = params.rotor_inertia_kg_m2;
  const Vector3d h_r(0.0, 0.0, -jr * residual_rotor_speed(state.rotor_speed_rad_s));
  const Vector3d h_r_dot(0.0, 0.0, -jr * residual_rotor_accel_rad_s2);
  const Vector3d J(params.inertia_xx_kg_m2, params.inertia_yy_kg_m2, params.inertia_zz_kg_m2);

  BodyAccelerations out;
  // m (V_dot + w x V) = F  ->  (3-16...3-18), corrected.
  out.velocity_dot_body_m_s2 = force / m - w.cross(V);
  // J w_dot = M - w x J w - w x h_r - h_r_dot  ->  (3-19...3-21).
  out.rate_dot_body_rad_s2 =
      (torque - w.cross(J.cwiseProduct(w)) - w.cross(h_r) - h_r_dot).cwiseQuotient(J);
  return out;
}

BodyAccelerations simplified_accelerations_impl(const VehicleParams& params,
                                                const VehicleState& state,
                                                const Matrix3d& R_ned_body,
                                                const Vector4d& thrust_N,
                                                const Vector4d& drag_torque_N_m,
                                                const ExternalWrench& wrench) {
  const Vector4d U = inputs_from_forces(thrust_N, drag_torque_N_m);
  const double u = state.velocity_body_m_s.x(), v = state.velocity_body_m_s.y(),
               w = state.velocity_body_m_s.z();
  const double p = state.rate_body_rad_s.x(), q = state.rate_body_rad_s.y(),
               r = state.rate_body_rad_s.z();
  const double g = params.gravity_m_s2;
  const double m = params.mass_kg;
  const double ixx = params.inertia_xx_kg_m2, iyy = params.inertia_yy_kg_m2,
               izz = params.inertia_zz_kg_m2;
  const double l = params.arm_length_m;
  // Third row of (3-5): (-sin th, sin ph cos th, cos ph cos th).
  const double g_x = g * R_ned_body(2, 0), g_y = g * R_ned_body(2, 1), g_z = g * R_ned_body(2, 2);
  const Vector3d& F = wrench.force_body_N;
  const Vector3d& M = wrench.torque_body_Nm;

  BodyAccelerations out;
  out.velocity_dot_body_m_s2 << g_x - (q * w - r * v) + F.x() / m,  // (3-29), corrected
      g_y - (r * u - p * w) + F.y() / m,                             // (3-30)
      g_z - (p * v - q * u) - U(0) / m + F.z() / m;                  // (3-31)
  out.rate_dot_body_rad_s2 << ((iyy - izz) * q * r + l * U(1) + M.x()) / ixx,  // (3-32)
      ((izz - ixx) * r * p + l * U(2) + M.y()) / iyy,                          // (3-33)
      ((ixx - iyy) * p * q + U(3) + M.z()) / izz;                              // (3-34)
  return out;
}

void add_scaled(VehicleState& x, const VehicleStateDerivative& k, double h) {
  x.position_ned_m += h * k.position_dot_ned_m_s;
  x.velocity_body_m_s += h * k.velocity_dot_body_m_s2;
  x.q_ned_body.w() += h * k.q_dot(0);
  x.q_ned_body.x() += h * k.q_dot(1);
  x.q_ned_body.y() += h * k.q_dot(2);
  x.q_ned_body.z() += h * k.q_dot(3);
  x.rate_body_rad_s += h * k.rate_dot_body_rad_s2;
  x.rotor_speed_rad_s += h * k.rotor_accel_rad_s2;
}

}  // namespace

StateVector to_vector(const VehicleState& s) {
  StateVector x;
  x.segment<3>(kPosN) = s.position_ned_m;
  x.segment<3>(kVelU) = s.velocity_body_m_s;
  x(kQuatW) = s.q_ned_body.w();
  x(kQuatX) = s.q_ned_body.x();
  x(kQuatY) = s.q_ned_body.y();
  x(kQuatZ) = s.q_ned_body.z();
  x.segment<3>(kRateP) = s.rate_body_rad_s;
  x.segment<4>(kRotor1) = s.rotor_speed_rad_s;
  return x;
}

StateVector to_vector(const VehicleStateDerivative& d) {
  StateVector x;
  x.segment<3>(kPosN) = d.position_dot_ned_m_s;
  x.segment<3>(kVelU) = d.velocity_dot_body_m_s2;
  x.segment<4>(kQuatW) = d.q_dot;
  x.segment<3>(kRateP) = d.rate_dot_body_rad_s2;
  x.segment<4>(kRotor1) = d.rotor_accel_rad_s2;
  return x;
}

VehicleState from_vector(const StateVector& x) {
  VehicleState s;
  s.position_ned_m = x.segment<3>(kPosN);
  s.velocity_body_m_s = x.segment<3>(kVelU);
  s.q_ned_body = Eigen::Quaterniond(x(kQuatW), x(kQuatX), x(kQuatY), x(kQuatZ));
  s.rate_body_rad_s = x.segment<3>(kRateP);
  s.rotor_speed_rad_s = x.segment<4>(kRotor1);
  return s;
}

Eigen::Vector3d rotor_position_body_m(const VehicleParams& params, int i) {
  const double l = params.arm_length_m;
  const double z = -params.rotor_height_m;
  assert(i >= 0 && i < 4);
  switch (i) {
    case 0: return {l, 0.0, z};
    case 1: return {0.0, l, z};
    case 2: return {-l, 0.0, z};
    default: return {0.0, -l, z};
  }
}

Eigen::Vector3d euler_rad(const VehicleState& state) {
  return math::euler_from_quat(state.q_ned_body.normalized());
}

double residual_rotor_speed(const Eigen::Vector4d& o) { return -o(0) + o(1) - o(2) + o(3); }

Eigen::Vector4d inputs_from_forces(const Eigen::Vector4d& T, const Eigen::Vector4d& MQ) {
  return {T.sum(), -T(1) + T(3), T(0) - T(2), -MQ(0) + MQ(1) - MQ(2) + MQ(3)};  // (3-37)
}

Eigen::Vector4d inputs_from_rotor_speeds(const VehicleParams& params,
                                         const Eigen::Vector4d& rotor_speed_rad_s) {
  const Vector4d sq = rotor_speed_rad_s.cwiseProduct(rotor_speed_rad_s);
  // (3-35), (3-36) into (3-37); (3-37) prints U2 = b(-O2^2 - O4^2).
  return inputs_from_forces(params.thrust_factor_N_s2 * sq, params.drag_factor_N_m_s2 * sq);
}

std::array<RotorLoads, 4> rotor_forces(const VehicleParams& params, const VehicleState& state,
                                       const VehicleEnvironment& environment) {
  if (params.fidelity == ModelFidelity::kComplete) {
    return complete_rotor_loads(params, state, rotation_ned_body(state.q_ned_body), environment);
  }
  std::array<RotorLoads, 4> loads;
  for (int i = 0; i < 4; ++i) {
    const double o = state.rotor_speed_rad_s(i);
    RotorLoads& L = loads[static_cast<std::size_t>(i)];
    L.thrust_N = params.thrust_factor_N_s2 * o * o;     // (3-35)
    L.drag_torque_N_m = params.drag_factor_N_m_s2 * o * o;  // (3-36)
  }
  return loads;
}

BodyAccelerations complete_accelerations(const VehicleParams& params, const VehicleState& state,
                                         const std::array<RotorLoads, 4>& loads,
                                         double residual_rotor_accel_rad_s2,
                                         const ExternalWrench& wrench,
                                         const VehicleEnvironment& environment) {
  return complete_accelerations_impl(params, state, rotation_ned_body(state.q_ned_body), loads,
                                     residual_rotor_accel_rad_s2, wrench, environment);
}

BodyAccelerations simplified_accelerations(const VehicleParams& params, const VehicleState& state,
                                           const Eigen::Vector4d& thrust_N,
                                           const Eigen::Vector4d& drag_torque_N_m,
                                           const ExternalWrench& wrench) {
  return simplified_accelerations_impl(params, state, rotation_ned_body(state.q_ned_body),
                                       thrust_N, drag_torque_N_m, wrench);
}

VehicleStateDerivative vehicle_derivative(const VehicleParams& params, const VehicleState& state,
                                          const Eigen::Vector4d& motor_voltage_V,
                                          const ExternalWrench& wrench,
                                          const VehicleEnvironment& environment) {
  if (motor_voltage_V.hasNaN()) {
    throw std::invalid_argument("vehicle_derivative: motor_voltage_V has a NaN entry");
  }
  const Matrix3d R = rotation_ned_body(state.q_ned_body);
  VehicleStateDerivative d;
  d.position_dot_ned_m_s = R * state.velocity_body_m_s;  // (3-4)
  const Eigen::Matrix<double, 4, 1> q_dot =
      math::quat_derivative(state.q_ned_body, state.rate_body_rad_s);
  d.q_dot = q_dot;
  const MotorCoefficients motor = motor_coefficients(params);
  for (int i = 0; i < 4; ++i) {  // (3-38), shared by both models
    d.rotor_accel_rad_s2(i) =
        rotor_acceleration_rad_s2(motor, state.rotor_speed_rad_s(i), motor_voltage_V(i));
  }

  BodyAccelerations a;
  if (params.fidelity == ModelFidelity::kComplete) {
    const std::array<RotorLoads, 4> loads = complete_rotor_loads(params, state, R, environment);
    a = complete_accelerations_impl(params, state, R, loads,
                                    residual_rotor_speed(d.rotor_accel_rad_s2), wrench,
                                    environment);
  } else {
    const Vector4d sq = state.rotor_speed_rad_s.cwiseProduct(state.rotor_speed_rad_s);
    a = simplified_accelerations_impl(params, state, R, params.thrust_factor_N_s2 * sq,
                                      params.drag_factor_N_m_s2 * sq, wrench);
  }
  d.velocity_dot_body_m_s2 = a.velocity_dot_body_m_s2;
  d.rate_dot_body_rad_s2 = a.rate_dot_body_rad_s2;
  return d;
}

VehicleState step_rk4(const VehicleParams& params, const VehicleState& state,
                      const Eigen::Vector4d& motor_voltage_V, double dt_s,
                      const ExternalWrench& wrench) {
  return step_rk4(params, state, motor_voltage_V, dt_s, wrench, VehicleEnvironment{});
}

VehicleState step_rk4(const VehicleParams& params, const VehicleState& state,
                      const Eigen::Vector4d& motor_voltage_V, double dt_s,
                      const ExternalWrench& wrench, const VehicleEnvironment& environment) {
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    throw std::invalid_argument("step_rk4: dt_s must be finite and > 0, got " +
                                std::to_string(dt_s));
  }
  const double h = dt_s;
  const VehicleStateDerivative k1 =
      vehicle_derivative(params, state, motor_voltage_V, wrench, environment);
  VehicleState x = state;
  add_scaled(x, k1, 0.5 * h);
  const VehicleStateDerivative k2 =
      vehicle_derivative(params, x, motor_voltage_V, wrench, environment);
  x = state;
  add_scaled(x, k2, 0.5 * h);
  const VehicleStateDerivative k3 =
      vehicle_derivative(params, x, motor_voltage_V, wrench, environment);
  x = state;
  add_scaled(x, k3, h);
  const VehicleStateDerivative k4 =
      vehicle_derivative(params, x, motor_voltage_V, wrench, environment);

  x = state;
  add_scaled(x, k1, h / 6.0);
  add_scaled(x, k2, h / 3.0);
  add_scaled(x, k3, h / 3.0);
  add_scaled(x, k4, h / 6.0);
  x.q_ned_body.normalize();
  x.rotor_speed_rad_s = x.rotor_speed_rad_s.cwiseMax(0.0);
  return x;
}

}  // namespace quadnav::vehicle
