#include "quadnav/vehicle/dynamics.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/rotor_kernel.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Array4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

FourRotorLoads to_lanes(const std::array<RotorLoads, 4>& loads) {
  FourRotorLoads f;
  for (int i = 0; i < 4; ++i) {
    const RotorLoads& L = loads[static_cast<std::size_t>(i)];
    f.thrust_N(i) = L.thrust_N;
    f.hub_force_u_N(i) = L.hub_force_u_N;
    f.hub_force_v_N(i) = L.hub_force_v_N;
    f.drag_torque_N_m(i) = L.drag_torque_N_m;
    f.rolling_moment_u_N_m(i) = L.rolling_moment_u_N_m;
    f.rolling_moment_v_N_m(i) = L.rolling_moment_v_N_m;
  }
  return f;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// VehicleModel
//
// The hot path (step_rk4 -> rk4_stage -> evaluate) keeps the state in plain scalars and the four
// rotors in Array4d lanes, and hands each derivative element straight to an RK4 stage update:
// no Eigen 3-vectors or 3x3 matrices are written and read back through memory, which made the
// processor wait on store forwarding (narrow stores read back by wide loads).

struct VehicleModel::Motion {
  double qw{1.0}, qx{0.0}, qy{0.0}, qz{0.0};  // q_ned_body as integrated (not unit in RK4 stages)
  // R_ned_body of the normalised q, (3-5), row by row.
  double r00{1.0}, r01{0.0}, r02{0.0}, r10{0.0}, r11{1.0}, r12{0.0}, r20{0.0}, r21{0.0}, r22{1.0};
  double u{0.0}, v{0.0}, w{0.0};     // body velocity
  double p{0.0}, q{0.0}, r{0.0};     // body rates
  double ua{0.0}, va{0.0}, wa{0.0};  // air-relative velocity V - R^T wind, body axes
  double z_ned_m{0.0};               // CoG height (NED z), for the ground effect
  Array4d omega{Array4d::Zero()};    // rotor speeds
};

struct VehicleModel::Hubs {
  Array4d u, v, w;               // V_air + w x r_i, body axes
  Array4d height_above_floor_m;  // infinite without the ground effect
};

struct VehicleModel::Accelerations {
  double u_dot{0.0}, v_dot{0.0}, w_dot{0.0};  // body axes
  double p_dot{0.0}, q_dot{0.0}, r_dot{0.0};
};

VehicleModel::VehicleModel(const VehicleParams& params)
    : VehicleModel((params.validate(), params), Unchecked{}) {}

VehicleModel::VehicleModel(const VehicleParams& params, Unchecked)
    : params_(params),
      rotor_(vehicle::rotor_coefficients(params)),
      motor_(vehicle::motor_coefficients(params)) {
  for (int i = 0; i < 4; ++i) {
    const Vector3d r = vehicle::rotor_position_body_m(params, i);
    rotor_position_body_m_[static_cast<std::size_t>(i)] = r;
    rotor_x_m_(i) = r.x();
    rotor_y_m_(i) = r.y();
  }
  rotor_z_m_ = -params.rotor_height_m;
  spin_sign_ = Array4d(rotor_spin_sign(0), rotor_spin_sign(1), rotor_spin_sign(2),
                       rotor_spin_sign(3));
  inertia_kg_m2_ = Vector3d(params.inertia_xx_kg_m2, params.inertia_yy_kg_m2,
                            params.inertia_zz_kg_m2);
  inv_inertia_kg_m2_ = inertia_kg_m2_.cwiseInverse();
  inertia_zy_kg_m2_ = params.inertia_zz_kg_m2 - params.inertia_yy_kg_m2;
  inertia_xz_kg_m2_ = params.inertia_xx_kg_m2 - params.inertia_zz_kg_m2;
  inertia_yx_kg_m2_ = params.inertia_yy_kg_m2 - params.inertia_xx_kg_m2;
  inv_mass_kg_ = 1.0 / params.mass_kg;
  // (3-38) on the rotor side: dOmega/dt = -Omega / tau - d / (eta r^2 J_t) Omega |Omega| +
  // u / (r k_m tau), i.e. the motor-side equation at Omega_m = r Omega, divided by r.
  motor_load_rotor_ = motor_.load_1_rad * motor_.gear_ratio;
  motor_gain_rotor_ = motor_.input_gain_rad_s2_V / motor_.gear_ratio;
  const double half_rho = 0.5 * params.air_density_kg_m3;
  drag_N_s2_m2_ = Vector3d(half_rho * params.drag_coefficient_x * params.drag_area_x_m2,
                           half_rho * params.drag_coefficient_y * params.drag_area_y_m2,
                           half_rho * params.drag_coefficient_z * params.drag_area_z_m2);
  weight_N_ = params.mass_kg * params.gravity_m_s2;
}

const Eigen::Vector3d& VehicleModel::rotor_position_body_m(int i) const {
  assert(i >= 0 && i < 4);
  return rotor_position_body_m_[static_cast<std::size_t>(i)];
}

VehicleModel::Motion VehicleModel::motion(const StateVector& x,
                                          const VehicleEnvironment& environment) const {
  Motion m;
  m.qw = x(kQuatW);
  m.qx = x(kQuatX);
  m.qy = x(kQuatY);
  m.qz = x(kQuatZ);
  // RK4 stages carry slightly non-unit quaternions; use the rotation they represent. Every entry
  // of R is quadratic in q, so weighting the products with 2 / |q|^2 (instead of the 2 of a unit
  // quaternion) gives R(q / |q|) without a square root.
  const double s = 2.0 / (m.qw * m.qw + m.qx * m.qx + m.qy * m.qy + m.qz * m.qz);
  const double sx = s * m.qx, sy = s * m.qy, sz = s * m.qz;
  const double wx = sx * m.qw, wy = sy * m.qw, wz = sz * m.qw;
  const double xx = sx * m.qx, xy = sy * m.qx, xz = sz * m.qx;
  const double yy = sy * m.qy, yz = sz * m.qy, zz = sz * m.qz;
  m.r00 = 1.0 - (yy + zz);  // (3-5)
  m.r01 = xy - wz;
  m.r02 = xz + wy;
  m.r10 = xy + wz;
  m.r11 = 1.0 - (xx + zz);
  m.r12 = yz - wx;
  m.r20 = xz - wy;
  m.r21 = yz + wx;
  m.r22 = 1.0 - (xx + yy);
  m.u = x(kVelU);
  m.v = x(kVelV);
  m.w = x(kVelW);
  m.p = x(kRateP);
  m.q = x(kRateQ);
  m.r = x(kRateR);
  m.z_ned_m = x(kPosD);
  m.omega = x.segment<4>(kRotor1).array();
  // Still air (the usual case) needs no rotation: V - R^T 0 is V exactly.
  const Vector3d& wind = environment.wind_ned_m_s;
  m.ua = m.u;
  m.va = m.v;
  m.wa = m.w;
  if (wind.x() != 0.0 || wind.y() != 0.0 || wind.z() != 0.0) {
    m.ua -= m.r00 * wind.x() + m.r10 * wind.y() + m.r20 * wind.z();
    m.va -= m.r01 * wind.x() + m.r11 * wind.y() + m.r21 * wind.z();
    m.wa -= m.r02 * wind.x() + m.r12 * wind.y() + m.r22 * wind.z();
  }
  return m;
}

VehicleModel::Hubs VehicleModel::hubs(const Motion& m, const VehicleEnvironment& environment) const {
  // Each hub has its own air-relative velocity V + w x r_i (hence its own mu and lambda).
  const double zr = rotor_z_m_;
  Hubs h;
  h.u = m.ua + (m.q * zr - m.r * rotor_y_m_);
  h.v = m.va + (m.r * rotor_x_m_ - m.p * zr);
  h.w = m.wa + (m.p * rotor_y_m_ - m.q * rotor_x_m_);
  if (rotor_.ground_effect) {
    // Hub height above the floor: floor - (z + row 2 of R . r_i).
    h.height_above_floor_m =
        environment.floor_z_ned_m -
        (m.z_ned_m + (m.r20 * rotor_x_m_ + m.r21 * rotor_y_m_ + m.r22 * zr));
  } else {
    h.height_above_floor_m = Array4d::Constant(std::numeric_limits<double>::infinity());
  }
  return h;
}

VehicleModel::Accelerations VehicleModel::complete(const Motion& m, const FourRotorLoads& L,
                                                   double residual_rotor_accel_rad_s2,
                                                   const ExternalWrench& wrench) const {
  const Vector3d& F_ext = wrench.force_body_N;
  const Vector3d& M_ext = wrench.torque_body_Nm;

  // Rotor forces (-H_u, -H_v, -T) at the hubs r_i (3-16...3-18), summed over the rotors.
  const double sum_hu = L.hub_force_u_N.sum();
  const double sum_hv = L.hub_force_v_N.sum();
  const double sum_t = L.thrust_N.sum();
  // Their moments, sum r_i x (-H_u, -H_v, -T) = (z_r sum H_v - sum y_i T_i,
  // sum x_i T_i - z_r sum H_u, sum (y_i H_u,i - x_i H_v,i)), plus the rolling moments s_i M_R
  // along the hub velocity and the yaw reactions -s_i M_Q.
  const double moment_x =
      (spin_sign_ * L.rolling_moment_u_N_m - rotor_y_m_ * L.thrust_N).sum() + rotor_z_m_ * sum_hv;
  const double moment_y =
      (spin_sign_ * L.rolling_moment_v_N_m + rotor_x_m_ * L.thrust_N).sum() - rotor_z_m_ * sum_hu;
  const double moment_z = (rotor_y_m_ * L.hub_force_u_N - rotor_x_m_ * L.hub_force_v_N -
                           spin_sign_ * L.drag_torque_N_m)
                              .sum();

  // Forces in body axes: gravity R^T [0 0 m g] (3-15, corrected), rotors, friction drag, wrench.
  const double force_x =
      weight_N_ * m.r20 - sum_hu - drag_N_s2_m2_.x() * m.ua * std::abs(m.ua) + F_ext.x();
  const double force_y =
      weight_N_ * m.r21 - sum_hv - drag_N_s2_m2_.y() * m.va * std::abs(m.va) + F_ext.y();
  const double force_z =
      weight_N_ * m.r22 - sum_t - drag_N_s2_m2_.z() * m.wa * std::abs(m.wa) + F_ext.z();

  // Rotor angular momentum in body axes h_r = (0, 0, h_z), h_z = -J_r Omega_r.
  const double jr = params_.rotor_inertia_kg_m2;
  const double omega_r = -m.omega(0) + m.omega(1) - m.omega(2) + m.omega(3);
  const double h_z = -jr * omega_r;
  const double h_z_dot = -jr * residual_rotor_accel_rad_s2;

  Accelerations a;
  // m (V_dot + w x V) = F  ->  (3-16...3-18), corrected.
  a.u_dot = force_x * inv_mass_kg_ - (m.q * m.w - m.r * m.v);
  a.v_dot = force_y * inv_mass_kg_ - (m.r * m.u - m.p * m.w);
  a.w_dot = force_z * inv_mass_kg_ - (m.p * m.v - m.q * m.u);
  // J w_dot = M - w x J w - w x h_r - h_r_dot  ->  (3-19...3-21), with w x J w =
  // ((J_z - J_y) q r, (J_x - J_z) r p, (J_y - J_x) p q) and w x h_r = (q h_z, -p h_z, 0).
  a.p_dot = (moment_x + M_ext.x() - inertia_zy_kg_m2_ * m.q * m.r - m.q * h_z) *
            inv_inertia_kg_m2_.x();
  a.q_dot = (moment_y + M_ext.y() - inertia_xz_kg_m2_ * m.r * m.p + m.p * h_z) *
            inv_inertia_kg_m2_.y();
  a.r_dot = (moment_z + M_ext.z() - inertia_yx_kg_m2_ * m.p * m.q - h_z_dot) *
            inv_inertia_kg_m2_.z();
  return a;
}

VehicleModel::Accelerations VehicleModel::simplified(const Motion& mo, const Vector4d& thrust_N,
                                                     const Vector4d& drag_torque_N_m,
                                                     const ExternalWrench& wrench) const {
  const Vector4d U = inputs_from_forces(thrust_N, drag_torque_N_m);
  const double u = mo.u, v = mo.v, w = mo.w;
  const double p = mo.p, q = mo.q, r = mo.r;
  const double g = params_.gravity_m_s2;
  const double m = params_.mass_kg;
  const double ixx = inertia_kg_m2_.x(), iyy = inertia_kg_m2_.y(), izz = inertia_kg_m2_.z();
  const double l = params_.arm_length_m;
  // Third row of (3-5): (-sin th, sin ph cos th, cos ph cos th).
  const double g_x = g * mo.r20, g_y = g * mo.r21, g_z = g * mo.r22;
  const Vector3d& F = wrench.force_body_N;
  const Vector3d& M = wrench.torque_body_Nm;

  Accelerations a;
  a.u_dot = g_x - (q * w - r * v) + F.x() / m;                    // (3-29), corrected
  a.v_dot = g_y - (r * u - p * w) + F.y() / m;                    // (3-30)
  a.w_dot = g_z - (p * v - q * u) - U(0) / m + F.z() / m;         // (3-31)
  a.p_dot = ((iyy - izz) * q * r + l * U(1) + M.x()) / ixx;       // (3-32)
  a.q_dot = ((izz - ixx) * r * p + l * U(2) + M.y()) / iyy;       // (3-33)
  a.r_dot = ((ixx - iyy) * p * q + U(3) + M.z()) / izz;           // (3-34)
  return a;
}

Eigen::Array4d VehicleModel::clamped_voltages(const Eigen::Vector4d& motor_voltage_V,
                                              const char* caller) const {
  if (motor_voltage_V.hasNaN()) {
    throw std::invalid_argument(std::string(caller) + ": motor_voltage_V has a NaN entry");
  }
  return motor_voltage_V.array().max(0.0).min(motor_.voltage_max_V);
}

template <typename Sink>
void VehicleModel::evaluate(const StateVector& x, const Array4d& clamped_voltage_V,
                            const ExternalWrench& wrench, const VehicleEnvironment& environment,
                            Sink& sink) const {
  const Motion m = motion(x, environment);
  // Kinematics (3-4) and the motors (3-38), shared by both models. Returns the rotor accelerations.
  const auto kinematics_and_motors = [&]() {
    sink.scalar(kPosN, (m.r00 * m.u + m.r01 * m.v) + m.r02 * m.w);
    sink.scalar(kPosE, (m.r10 * m.u + m.r11 * m.v) + m.r12 * m.w);
    sink.scalar(kPosD, (m.r20 * m.u + m.r21 * m.v) + m.r22 * m.w);
    const Vector4d q_dot = math::quat_derivative(Eigen::Quaterniond(m.qw, m.qx, m.qy, m.qz),
                                                 Vector3d(m.p, m.q, m.r));
    sink.scalar(kQuatW, q_dot(0));
    sink.scalar(kQuatX, q_dot(1));
    sink.scalar(kQuatY, q_dot(2));
    sink.scalar(kQuatZ, q_dot(3));
    // (3-38) on the rotor side (see the constructor).
    const Array4d rotor_accel = clamped_voltage_V * motor_gain_rotor_ -
                                m.omega * motor_.inv_tau_1_s -
                                motor_load_rotor_ * m.omega * m.omega.abs();
    sink.rotors(rotor_accel);
    return rotor_accel;
  };

  Accelerations a;
  if (params_.fidelity == ModelFidelity::kComplete) {
    // The rotors' inflow first: its square roots and division are the longest dependency chain
    // here, and the kinematics and motors do not need it (so they overlap with it).
    const Hubs h = hubs(m, environment);
    const detail::RotorInflow<Array4d> inflow =
        detail::rotor_inflow(rotor_, m.omega, h.u, h.v, h.height_above_floor_m);
    const Array4d rotor_accel = kinematics_and_motors();
    const detail::RotorKernelLoads<Array4d> k =
        detail::rotor_loads_from_inflow(rotor_, inflow, h.u, h.v, h.w);
    FourRotorLoads L;
    L.thrust_N = k.thrust_N;
    L.hub_force_u_N = k.hub_force_u_N;
    L.hub_force_v_N = k.hub_force_v_N;
    L.drag_torque_N_m = k.drag_torque_N_m;
    L.rolling_moment_u_N_m = k.rolling_moment_u_N_m;
    L.rolling_moment_v_N_m = k.rolling_moment_v_N_m;
    const double residual_accel =
        -rotor_accel(0) + rotor_accel(1) - rotor_accel(2) + rotor_accel(3);
    a = complete(m, L, residual_accel, wrench);
  } else {
    kinematics_and_motors();
    const Vector4d sq = m.omega.matrix().cwiseProduct(m.omega.matrix());
    a = simplified(m, params_.thrust_factor_N_s2 * sq, params_.drag_factor_N_m_s2 * sq, wrench);
  }
  sink.scalar(kVelU, a.u_dot);
  sink.scalar(kVelV, a.v_dot);
  sink.scalar(kVelW, a.w_dot);
  sink.scalar(kRateP, a.p_dot);
  sink.scalar(kRateQ, a.q_dot);
  sink.scalar(kRateR, a.r_dot);
}

namespace {

// Stores the derivative.
struct DerivativeSink {
  StateVector& d;
  void scalar(int i, double k) { d(i) = k; }
  void rotors(const Array4d& k) { d.segment<4>(kRotor1) = k.matrix(); }
};

}  // namespace

// An RK4 stage update with k_i, element by element: next = base + a k (if next is set) and
// sum += b k. The rotors go as one Array4d both ways, so that the next stage reads them as it
// wrote them.
struct VehicleModel::StageSink {
  const StateVector& base;
  double a;
  StateVector* next;
  double b;
  StateVector& sum;
  void scalar(int i, double k) {
    if (next != nullptr) (*next)(i) = base(i) + a * k;
    sum(i) += b * k;
  }
  void rotors(const Array4d& k) {
    if (next != nullptr) {
      next->segment<4>(kRotor1) = (base.segment<4>(kRotor1).array() + a * k).matrix();
    }
    sum.segment<4>(kRotor1) = (sum.segment<4>(kRotor1).array() + b * k).matrix();
  }
};
// The inner loop of every simulation: flatten inlines everything it calls (motion, hubs, the
// rotor kernel, complete) so that the values stay in registers and the inflow chain overlaps with
// the independent work after it.
[[gnu::flatten]] void VehicleModel::rk4_stage(const StateVector& x,
                                              const Array4d& clamped_voltage_V,
                                              const ExternalWrench& wrench,
                                              const VehicleEnvironment& environment,
                                              StageSink& sink) const {
  evaluate(x, clamped_voltage_V, wrench, environment, sink);
}

StateVector VehicleModel::derivative(const StateVector& x, const Eigen::Vector4d& motor_voltage_V,
                                     const ExternalWrench& wrench,
                                     const VehicleEnvironment& environment) const {
  StateVector d;
  DerivativeSink sink{d};
  evaluate(x, clamped_voltages(motor_voltage_V, "VehicleModel::derivative"), wrench, environment, sink);
  return d;
}

VehicleStateDerivative VehicleModel::derivative(const VehicleState& state,
                                                const Eigen::Vector4d& motor_voltage_V,
                                                const ExternalWrench& wrench,
                                                const VehicleEnvironment& environment) const {
  const StateVector d = derivative(to_vector(state), motor_voltage_V, wrench, environment);
  VehicleStateDerivative out;
  out.position_dot_ned_m_s = d.segment<3>(kPosN);
  out.velocity_dot_body_m_s2 = d.segment<3>(kVelU);
  out.q_dot = d.segment<4>(kQuatW);
  out.rate_dot_body_rad_s2 = d.segment<3>(kRateP);
  out.rotor_accel_rad_s2 = d.segment<4>(kRotor1);
  return out;
}

VehicleState VehicleModel::step_rk4(const VehicleState& state,
                                    const Eigen::Vector4d& motor_voltage_V, double dt_s,
                                    const ExternalWrench& wrench,
                                    const VehicleEnvironment& environment) const {
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    throw std::invalid_argument("step_rk4: dt_s must be finite and > 0, got " +
                                std::to_string(dt_s));
  }
  // The inputs are held over the step: check and clamp them once.
  const Array4d u = clamped_voltages(motor_voltage_V, "step_rk4");
  const double h = dt_s;
  // Classical RK4, x = x0 + h/6 k1 + h/3 k2 + h/3 k3 + h/6 k4 summed in that order, each k_i
  // used for the next stage's state and the sum as soon as it is computed. (The sum starts as its
  // own copy of the state, not a copy of x0, which would read x0 back right after writing it.)
  const StateVector x0 = to_vector(state);
  StateVector sum = to_vector(state);
  StateVector x1, x2, x3;
  StageSink s1{x0, 0.5 * h, &x1, h / 6.0, sum};
  rk4_stage(x0, u, wrench, environment, s1);
  StageSink s2{x0, 0.5 * h, &x2, h / 3.0, sum};
  rk4_stage(x1, u, wrench, environment, s2);
  StageSink s3{x0, h, &x3, h / 3.0, sum};
  rk4_stage(x2, u, wrench, environment, s3);
  StageSink s4{x0, 0.0, nullptr, h / 6.0, sum};
  rk4_stage(x3, u, wrench, environment, s4);
  // Renormalise the quaternion and keep the rotor speeds >= 0, reading the sum element by element.
  const double qw = sum(kQuatW), qx = sum(kQuatX), qy = sum(kQuatY), qz = sum(kQuatZ);
  const double inv_norm = 1.0 / std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  VehicleState out;
  out.position_ned_m = Vector3d(sum(kPosN), sum(kPosE), sum(kPosD));
  out.velocity_body_m_s = Vector3d(sum(kVelU), sum(kVelV), sum(kVelW));
  out.q_ned_body = Eigen::Quaterniond(qw * inv_norm, qx * inv_norm, qy * inv_norm, qz * inv_norm);
  out.rate_body_rad_s = Vector3d(sum(kRateP), sum(kRateQ), sum(kRateR));
  out.rotor_speed_rad_s = sum.segment<4>(kRotor1).cwiseMax(0.0);
  return out;
}

std::array<RotorLoads, 4> VehicleModel::rotor_forces(const VehicleState& state,
                                                     const VehicleEnvironment& environment) const {
  std::array<RotorLoads, 4> out;
  if (params_.fidelity == ModelFidelity::kComplete) {
    // The derivative's own hub velocities and heights, one rotor at a time with the diagnostics.
    const Motion m = motion(to_vector(state), environment);
    const Hubs h = hubs(m, environment);
    for (int i = 0; i < 4; ++i) {
      const Vector3d hub(h.u(i), h.v(i), h.w(i));
      out[static_cast<std::size_t>(i)] =
          rotor_loads(rotor_, m.omega(i), hub, h.height_above_floor_m(i));
    }
    return out;
  }
  for (int i = 0; i < 4; ++i) {
    const double o = state.rotor_speed_rad_s(i);
    RotorLoads& L = out[static_cast<std::size_t>(i)];
    L.thrust_N = params_.thrust_factor_N_s2 * o * o;         // (3-35)
    L.drag_torque_N_m = params_.drag_factor_N_m_s2 * o * o;  // (3-36)
  }
  return out;
}

BodyAccelerations VehicleModel::complete_accelerations(const VehicleState& state,
                                                       const std::array<RotorLoads, 4>& loads,
                                                       double residual_rotor_accel_rad_s2,
                                                       const ExternalWrench& wrench,
                                                       const VehicleEnvironment& environment) const {
  const Accelerations a = complete(motion(to_vector(state), environment), to_lanes(loads),
                                   residual_rotor_accel_rad_s2, wrench);
  BodyAccelerations out;
  out.velocity_dot_body_m_s2 = Vector3d(a.u_dot, a.v_dot, a.w_dot);
  out.rate_dot_body_rad_s2 = Vector3d(a.p_dot, a.q_dot, a.r_dot);
  return out;
}

BodyAccelerations VehicleModel::simplified_accelerations(const VehicleState& state,
                                                         const Eigen::Vector4d& thrust_N,
                                                         const Eigen::Vector4d& drag_torque_N_m,
                                                         const ExternalWrench& wrench) const {
  const Accelerations a =
      simplified(motion(to_vector(state), VehicleEnvironment{}), thrust_N, drag_torque_N_m, wrench);
  BodyAccelerations out;
  out.velocity_dot_body_m_s2 = Vector3d(a.u_dot, a.v_dot, a.w_dot);
  out.rate_dot_body_rad_s2 = Vector3d(a.p_dot, a.q_dot, a.r_dot);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Free functions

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

}  // namespace quadnav::vehicle
