#include "quadnav/vehicle/dynamics.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

void expect_vec_near(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double tol,
                     const char* what) {
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_NEAR(a(i), b(i), tol) << what << "[" << i << "]";
}

TEST(Dynamics, SimplifiedModelHoversAtOmegaH) {
  VehicleParams p;
  p.fidelity = ModelFidelity::kSimplified;
  const VehicleState s = test::hover_state(p);
  const double omega_h = p.hover_rotor_speed_rad_s();
  EXPECT_NEAR(p.thrust_factor_N_s2 * omega_h * omega_h, p.mass_kg * p.gravity_m_s2 / 4.0, 1e-12);
  const VehicleStateDerivative d =
      VehicleModel(p).derivative(s, test::steady_voltages(p, s.rotor_speed_rad_s));
  expect_vec_near(d.velocity_dot_body_m_s2, Vector3d::Zero(), 1e-12, "v_dot");
  expect_vec_near(d.rate_dot_body_rad_s2, Vector3d::Zero(), 1e-12, "w_dot");
  expect_vec_near(d.rotor_accel_rad_s2, Vector4d::Zero(), 1e-9, "Omega_dot");
  expect_vec_near(d.position_dot_ned_m_s, Vector3d::Zero(), 0.0, "p_dot");
}

TEST(Dynamics, CompleteModelReducesToSimplifiedAtRestWithTheSameRotorLoads) {
  const VehicleParams complete;
  VehicleParams simplified = complete;
  simplified.fidelity = ModelFidelity::kSimplified;
  std::mt19937_64 gen(7);
  for (int k = 0; k < 50; ++k) {
    VehicleState s;
    s.position_ned_m = Vector3d(test::uniform(gen, 0, 4), test::uniform(gen, 0, 4), -1.0);
    s.q_ned_body = test::random_attitude(gen, 0.8);
    for (int i = 0; i < 4; ++i) s.rotor_speed_rad_s(i) = test::uniform(gen, 120.0, 300.0);
    const Vector4d u = test::steady_voltages(complete, s.rotor_speed_rad_s);
    const VehicleStateDerivative d = VehicleModel(complete).derivative(s, u);
    const std::array<RotorLoads, 4> loads = VehicleModel(complete).rotor_forces(s);
    Vector4d thrust, torque;
    for (int i = 0; i < 4; ++i) {
      const RotorLoads& L = loads[static_cast<std::size_t>(i)];
      EXPECT_EQ(L.hub_force_u_N, 0.0);
      EXPECT_EQ(L.hub_force_v_N, 0.0);
      EXPECT_EQ(L.rolling_moment_u_N_m, 0.0);
      EXPECT_EQ(L.rolling_moment_v_N_m, 0.0);
      thrust(i) = L.thrust_N;
      torque(i) = L.drag_torque_N_m;
    }
    const BodyAccelerations a = VehicleModel(complete).simplified_accelerations(s, thrust, torque);
    expect_vec_near(d.velocity_dot_body_m_s2, a.velocity_dot_body_m_s2, 1e-12, "v_dot");
    expect_vec_near(d.rate_dot_body_rad_s2, a.rate_dot_body_rad_s2, 1e-12, "w_dot");
    // And the simplified fidelity is simplified_accelerations with b Omega^2, d Omega^2.
    const Vector4d sq = s.rotor_speed_rad_s.cwiseProduct(s.rotor_speed_rad_s);
    const BodyAccelerations b = VehicleModel(simplified).simplified_accelerations(
        s, simplified.thrust_factor_N_s2 * sq, simplified.drag_factor_N_m_s2 * sq);
    const VehicleStateDerivative ds = VehicleModel(simplified).derivative(s, u);
    expect_vec_near(ds.velocity_dot_body_m_s2, b.velocity_dot_body_m_s2, 1e-15, "v_dot simpl");
    expect_vec_near(ds.rate_dot_body_rad_s2, b.rate_dot_body_rad_s2, 1e-15, "w_dot simpl");
  }
}

TEST(Dynamics, TranslationalEquationsAreNewtonInARotatingFrame) {
  // With no aerodynamic loads, the NED acceleration d/dt (R V) must be exactly gravity; this
  // fixes the signs of q w - r v, r u - p w, p v - q u (thesis typos in (3-16), (3-18)).
  VehicleParams p;
  p.drag_coefficient_x = p.drag_coefficient_y = p.drag_coefficient_z = 0.0;
  std::mt19937_64 gen(11);
  for (int k = 0; k < 20; ++k) {
    VehicleState s;
    s.q_ned_body = test::random_attitude(gen, 1.0);
    s.velocity_body_m_s = Vector3d(test::uniform(gen, -3, 3), test::uniform(gen, -3, 3),
                                   test::uniform(gen, -3, 3));
    s.rate_body_rad_s = Vector3d(test::uniform(gen, -2, 2), test::uniform(gen, -2, 2),
                                 test::uniform(gen, -2, 2));
    const VehicleStateDerivative d = VehicleModel(p).derivative(s, Vector4d::Zero());
    const Matrix3d R = s.q_ned_body.toRotationMatrix();
    // d/dt (R V) = R (w x V) + R V_dot.
    const Vector3d a_ned = R * (s.rate_body_rad_s.cross(s.velocity_body_m_s) + d.velocity_dot_body_m_s2);
    expect_vec_near(a_ned, Vector3d(0.0, 0.0, p.gravity_m_s2), 1e-12, "a_ned");
    // The corrected (3-16...3-18) in Euler form.
    const Vector3d e = euler_rad(s);
    const double ph = e(0), th = e(1);
    const double u = s.velocity_body_m_s(0), v = s.velocity_body_m_s(1), w = s.velocity_body_m_s(2);
    const double pr = s.rate_body_rad_s(0), q = s.rate_body_rad_s(1), r = s.rate_body_rad_s(2);
    const double g = p.gravity_m_s2;
    EXPECT_NEAR(d.velocity_dot_body_m_s2(0), -(g * std::sin(th) + q * w - r * v), 1e-12);
    EXPECT_NEAR(d.velocity_dot_body_m_s2(1), g * std::cos(th) * std::sin(ph) - r * u + pr * w, 1e-12);
    EXPECT_NEAR(d.velocity_dot_body_m_s2(2), g * std::cos(th) * std::cos(ph) - pr * v + q * u, 1e-12);
  }
}

TEST(Dynamics, KinematicsFollowThreeFourAndTheEulerRates) {
  const VehicleParams p;
  std::mt19937_64 gen(5);
  VehicleState s = test::hover_state(p);
  s.q_ned_body = math::quat_from_euler(0.3, -0.2, 1.1);
  s.velocity_body_m_s = Vector3d(1.0, -0.5, 0.2);
  s.rate_body_rad_s = Vector3d(0.4, -0.7, 0.9);
  const VehicleStateDerivative d = VehicleModel(p).derivative(s, Vector4d::Constant(5.0));
  expect_vec_near(d.position_dot_ned_m_s,
                  math::dcm_from_euler(0.3, -0.2, 1.1) * s.velocity_body_m_s, 1e-14, "(3-4)");
  // Euler rates from the quaternion derivative, by central differences, against (3-2).
  const double h = 1e-6;
  auto euler_at = [&](double t) {
    Eigen::Quaterniond q(s.q_ned_body.w() + t * d.q_dot(0), s.q_ned_body.x() + t * d.q_dot(1),
                         s.q_ned_body.y() + t * d.q_dot(2), s.q_ned_body.z() + t * d.q_dot(3));
    return math::euler_from_quat(q.normalized());
  };
  const Vector3d euler_dot = (euler_at(h) - euler_at(-h)) / (2.0 * h);
  expect_vec_near(euler_dot, math::euler_rate_matrix(0.3, -0.2) * s.rate_body_rad_s, 1e-8, "(3-2)");
}

TEST(Dynamics, GyroscopicTermsHaveTheDerivedSigns) {
  VehicleParams with_jr;
  VehicleParams without_jr = with_jr;
  without_jr.rotor_inertia_kg_m2 = 0.0;
  VehicleState s = test::hover_state(with_jr);
  const double oh = with_jr.hover_rotor_speed_rad_s();
  s.rotor_speed_rad_s = Vector4d(oh - 20.0, oh + 20.0, oh - 20.0, oh + 20.0);
  const double omega_r = residual_rotor_speed(s.rotor_speed_rad_s);
  ASSERT_NEAR(omega_r, 80.0, 1e-12);
  const Vector4d u = test::steady_voltages(with_jr, s.rotor_speed_rad_s);
  const double jr = with_jr.rotor_inertia_kg_m2;

  s.rate_body_rad_s = Vector3d(1.0, 0.0, 0.0);  // rolling right
  double dq = VehicleModel(with_jr).derivative(s, u).rate_dot_body_rad_s2(1) -
              VehicleModel(without_jr).derivative(s, u).rate_dot_body_rad_s2(1);
  EXPECT_LT(dq, 0.0);  // (3-20): -J_r p Omega_r
  EXPECT_NEAR(dq, -jr * 1.0 * omega_r / with_jr.inertia_yy_kg_m2, 1e-12);

  s.rate_body_rad_s = Vector3d(0.0, 1.0, 0.0);  // pitching up
  double dp = VehicleModel(with_jr).derivative(s, u).rate_dot_body_rad_s2(0) -
              VehicleModel(without_jr).derivative(s, u).rate_dot_body_rad_s2(0);
  EXPECT_GT(dp, 0.0);  // (3-19): +J_r q Omega_r
  EXPECT_NEAR(dp, jr * 1.0 * omega_r / with_jr.inertia_xx_kg_m2, 1e-12);

  // (3-21): +J_r dOmega_r/dt. Speed rotors 2 and 4 up: the body yaws the other way than their
  // spin (they spin about -z, so the body is pushed about +z).
  s.rate_body_rad_s.setZero();
  const Vector4d u_step = u + Vector4d(0.0, 2.0, 0.0, 2.0);
  const VehicleStateDerivative d = VehicleModel(with_jr).derivative(s, u_step);
  const double omega_r_dot = residual_rotor_speed(d.rotor_accel_rad_s2);
  EXPECT_GT(omega_r_dot, 0.0);
  const double dr = d.rate_dot_body_rad_s2(2) -
                    VehicleModel(without_jr).derivative(s, u_step).rate_dot_body_rad_s2(2);
  EXPECT_GT(dr, 0.0);
  EXPECT_NEAR(dr, jr * omega_r_dot / with_jr.inertia_zz_kg_m2, 1e-12);
}

TEST(Dynamics, HubForcesInForwardFlightPitchTheNoseUp) {
  const VehicleParams p;
  VehicleParams simplified = p;
  simplified.fidelity = ModelFidelity::kSimplified;
  VehicleState s = test::hover_state(p);
  s.velocity_body_m_s = Vector3d(2.0, 0.0, 0.0);
  const Vector4d u = test::steady_voltages(p, s.rotor_speed_rad_s);
  const VehicleStateDerivative d = VehicleModel(p).derivative(s, u);
  const std::array<RotorLoads, 4> loads = VehicleModel(p).rotor_forces(s);
  double sum_hu = 0.0;
  for (const RotorLoads& L : loads) sum_hu += L.hub_force_u_N;
  EXPECT_GT(sum_hu, 0.0);
  // Hubs above the CoG: -H_u at z = -h gives +h sum H_u, nose up (3-20).
  EXPECT_GT(d.rate_dot_body_rad_s2(1), 0.0);
  EXPECT_NEAR(d.rate_dot_body_rad_s2(1), p.rotor_height_m * sum_hu / p.inertia_yy_kg_m2, 1e-12);
  EXPECT_NEAR(d.rate_dot_body_rad_s2(0), 0.0, 1e-12);  // equal rotors: rolling moments cancel
  EXPECT_LT(d.velocity_dot_body_m_s2(0), -sum_hu / p.mass_kg + 1e-12);  // hub force + drag
  const VehicleStateDerivative ds = VehicleModel(simplified).derivative(s, u);
  EXPECT_EQ(ds.rate_dot_body_rad_s2(1), 0.0);
  EXPECT_EQ(ds.velocity_dot_body_m_s2(0), 0.0);
}

TEST(Dynamics, RollingMomentsFollowTheAdvancingBlade) {
  // Rotors 1, 3 (clockwise seen from above) faster: in forward flight their advancing blade is
  // on the left, so they roll the body right (+p); in flight to the right it is at the front, so
  // they pitch the nose up (+q). The thesis's (-1)^i would give the opposite signs.
  const VehicleParams p;
  const double oh = p.hover_rotor_speed_rad_s();
  VehicleState s = test::hover_state(p);
  s.rotor_speed_rad_s = Vector4d(oh + 30.0, oh - 30.0, oh + 30.0, oh - 30.0);
  const Vector4d u = test::steady_voltages(p, s.rotor_speed_rad_s);

  s.velocity_body_m_s = Vector3d(2.0, 0.0, 0.0);
  const std::array<RotorLoads, 4> fwd = VehicleModel(p).rotor_forces(s);
  double roll = 0.0;
  for (int i = 0; i < 4; ++i) {
    roll += rotor_spin_sign(i) * fwd[static_cast<std::size_t>(i)].rolling_moment_u_N_m;
  }
  EXPECT_GT(roll, 0.0);
  EXPECT_NEAR(VehicleModel(p).derivative(s, u).rate_dot_body_rad_s2(0), roll / p.inertia_xx_kg_m2, 1e-12);

  s.velocity_body_m_s = Vector3d(0.0, 2.0, 0.0);
  const std::array<RotorLoads, 4> side = VehicleModel(p).rotor_forces(s);
  double pitch = 0.0, sum_hv = 0.0;
  for (int i = 0; i < 4; ++i) {
    pitch += rotor_spin_sign(i) * side[static_cast<std::size_t>(i)].rolling_moment_v_N_m;
    sum_hv += side[static_cast<std::size_t>(i)].hub_force_v_N;
  }
  EXPECT_GT(pitch, 0.0);
  const VehicleStateDerivative d = VehicleModel(p).derivative(s, u);
  EXPECT_NEAR(d.rate_dot_body_rad_s2(1), pitch / p.inertia_yy_kg_m2, 1e-12);
  // Sideways hub forces at z = -h roll the body left (3-19: -h sum H_v).
  EXPECT_GT(sum_hv, 0.0);
  EXPECT_NEAR(d.rate_dot_body_rad_s2(0), -p.rotor_height_m * sum_hv / p.inertia_xx_kg_m2, 1e-12);
}

TEST(Dynamics, UnequalSpeedsYawTheBody) {
  for (ModelFidelity fidelity : {ModelFidelity::kSimplified, ModelFidelity::kComplete}) {
    VehicleParams p;
    p.fidelity = fidelity;
    const double oh = p.hover_rotor_speed_rad_s();
    VehicleState s = test::hover_state(p);
    s.rotor_speed_rad_s = Vector4d(oh - 10.0, oh + 10.0, oh - 10.0, oh + 10.0);
    const VehicleStateDerivative d =
        VehicleModel(p).derivative(s, test::steady_voltages(p, s.rotor_speed_rad_s));
    const std::array<RotorLoads, 4> loads = VehicleModel(p).rotor_forces(s);
    Vector4d mq;
    for (int i = 0; i < 4; ++i) mq(i) = loads[static_cast<std::size_t>(i)].drag_torque_N_m;
    EXPECT_GT(d.rate_dot_body_rad_s2(2), 0.0);  // 2, 4 faster: nose right
    EXPECT_NEAR(d.rate_dot_body_rad_s2(2), (-mq(0) + mq(1) - mq(2) + mq(3)) / p.inertia_zz_kg_m2,
                1e-9);
    EXPECT_NEAR(d.rate_dot_body_rad_s2(0), 0.0, 1e-12);
    EXPECT_NEAR(d.rate_dot_body_rad_s2(1), 0.0, 1e-12);
  }
  const VehicleParams p;
  const double oh = p.hover_rotor_speed_rad_s();
  const Vector4d o(oh - 10.0, oh + 10.0, oh - 10.0, oh + 10.0);
  EXPECT_NEAR(inputs_from_rotor_speeds(p, o)(3), p.drag_factor_N_m_s2 * 8.0 * oh * 10.0 * 1.0, 1e-12);
}

TEST(Dynamics, InputsFromRotorSpeedsFollowCorrectedThreeThirtySeven) {
  const VehicleParams p;
  const Vector4d o(200.0, 210.0, 190.0, 230.0);
  const Vector4d U = inputs_from_rotor_speeds(p, o);
  const double b = p.thrust_factor_N_s2, d = p.drag_factor_N_m_s2;
  EXPECT_NEAR(U(0), b * (200.0 * 200.0 + 210.0 * 210.0 + 190.0 * 190.0 + 230.0 * 230.0), 1e-12);
  EXPECT_NEAR(U(1), b * (-210.0 * 210.0 + 230.0 * 230.0), 1e-12);  // (3-37) prints -O2^2 - O4^2
  EXPECT_NEAR(U(2), b * (200.0 * 200.0 - 190.0 * 190.0), 1e-12);
  EXPECT_NEAR(U(3), d * (-200.0 * 200.0 + 210.0 * 210.0 - 190.0 * 190.0 + 230.0 * 230.0), 1e-12);
  // The rolling moment the complete model gets from l(-T2 + T4) is l U2 (3-32).
  VehicleParams s = p;
  s.fidelity = ModelFidelity::kSimplified;
  VehicleState st;
  st.rotor_speed_rad_s = o;
  EXPECT_NEAR(VehicleModel(s).derivative(st, test::steady_voltages(s, o)).rate_dot_body_rad_s2(0),
              p.arm_length_m * U(1) / p.inertia_xx_kg_m2, 1e-12);
}

TEST(Dynamics, ExternalWrenchIsAddedInBothModels) {
  for (ModelFidelity fidelity : {ModelFidelity::kSimplified, ModelFidelity::kComplete}) {
    VehicleParams p;
    p.fidelity = fidelity;
    VehicleState s = test::hover_state(p);
    s.velocity_body_m_s = Vector3d(0.5, 0.2, -0.1);
    s.rate_body_rad_s = Vector3d(0.1, 0.2, 0.3);
    const Vector4d u = test::steady_voltages(p, s.rotor_speed_rad_s);
    ExternalWrench wrench;
    wrench.force_body_N = Vector3d(0.1, -0.2, 0.3);
    wrench.torque_body_Nm = Vector3d(-0.01, 0.02, 0.005);
    const VehicleStateDerivative d0 = VehicleModel(p).derivative(s, u);
    const VehicleStateDerivative d1 = VehicleModel(p).derivative(s, u, wrench);
    expect_vec_near(d1.velocity_dot_body_m_s2 - d0.velocity_dot_body_m_s2,
                    wrench.force_body_N / p.mass_kg, 1e-12, "dv");
    const Vector3d J(p.inertia_xx_kg_m2, p.inertia_yy_kg_m2, p.inertia_zz_kg_m2);
    expect_vec_near(d1.rate_dot_body_rad_s2 - d0.rate_dot_body_rad_s2,
                    wrench.torque_body_Nm.cwiseQuotient(J), 1e-12, "dw");
  }
}

TEST(Dynamics, WindActsLikeTheOppositeAirspeed) {
  const VehicleParams p;
  VehicleState moving = test::hover_state(p);
  moving.q_ned_body = math::quat_from_euler(0.1, -0.2, 0.7);
  moving.velocity_body_m_s = Vector3d(1.5, -0.5, 0.3);
  VehicleState still = moving;
  still.velocity_body_m_s.setZero();
  VehicleEnvironment wind;
  wind.wind_ned_m_s = -(moving.q_ned_body.toRotationMatrix() * moving.velocity_body_m_s);
  const Vector4d u = test::steady_voltages(p, moving.rotor_speed_rad_s);
  const VehicleStateDerivative a = VehicleModel(p).derivative(moving, u);
  const VehicleStateDerivative b = VehicleModel(p).derivative(still, u, {}, wind);
  // Same aerodynamic forces and moments; only the w x V term differs.
  expect_vec_near(a.rate_dot_body_rad_s2, b.rate_dot_body_rad_s2, 1e-12, "w_dot");
  expect_vec_near(a.velocity_dot_body_m_s2 + moving.rate_body_rad_s.cross(moving.velocity_body_m_s),
                  b.velocity_dot_body_m_s2, 1e-12, "v_dot");
}

TEST(Dynamics, GroundEffectLiftsTheLowerRotorMore) {
  VehicleParams p;
  p.ground_effect = true;
  VehicleState s = test::hover_state(p);
  s.position_ned_m.z() = -0.15;  // CoG 0.15 m above the floor at z = 0
  s.q_ned_body = math::quat_from_euler(0.3, 0.0, 0.0);  // right side (rotor 2) down
  const std::array<RotorLoads, 4> near_floor = VehicleModel(p).rotor_forces(s);
  EXPECT_GT(near_floor[1].thrust_N, near_floor[3].thrust_N);
  EXPECT_GT(near_floor[1].induced_velocity_change_m_s, 0.0);
  VehicleEnvironment high_floor;
  high_floor.floor_z_ned_m = 100.0;
  const std::array<RotorLoads, 4> far = VehicleModel(p).rotor_forces(s, high_floor);
  EXPECT_NEAR(far[1].thrust_N / far[3].thrust_N, 1.0, 1e-5);
  p.ground_effect = false;
  const std::array<RotorLoads, 4> off = VehicleModel(p).rotor_forces(s);
  EXPECT_EQ(off[1].thrust_N, off[3].thrust_N);
}

TEST(Dynamics, RejectsNaNVoltageAndBadStep) {
  const VehicleParams p;
  const VehicleState s = test::hover_state(p);
  Vector4d u = Vector4d::Constant(5.0);
  u(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)VehicleModel(p).derivative(s, u), std::invalid_argument);
  EXPECT_THROW((void)VehicleModel(p).step_rk4(s, Vector4d::Constant(5.0), 0.0), std::invalid_argument);
  EXPECT_THROW((void)VehicleModel(p).step_rk4(s, Vector4d::Constant(5.0), -1e-3), std::invalid_argument);
  EXPECT_THROW((void)VehicleModel(p).step_rk4(s, Vector4d::Constant(5.0), std::numeric_limits<double>::infinity()),
               std::invalid_argument);
}

TEST(Dynamics, StateVectorRoundTrips) {
  VehicleState s;
  s.position_ned_m = Vector3d(1, 2, 3);
  s.velocity_body_m_s = Vector3d(4, 5, 6);
  s.q_ned_body = math::quat_from_euler(0.1, 0.2, 0.3);
  s.rate_body_rad_s = Vector3d(7, 8, 9);
  s.rotor_speed_rad_s = Vector4d(10, 11, 12, 13);
  const StateVector x = to_vector(s);
  EXPECT_EQ(x(kPosD), 3.0);
  EXPECT_EQ(x(kQuatW), s.q_ned_body.w());
  EXPECT_EQ(x(kRotor4), 13.0);
  EXPECT_EQ(to_vector(from_vector(x)), x);
}

TEST(Dynamics, StepKeepsTheQuaternionUnitAndRotorsNonNegative) {
  const VehicleParams p;
  VehicleState s = test::hover_state(p);
  s.rotor_speed_rad_s = Vector4d(1e-3, 0.0, 50.0, 0.0);
  s.rate_body_rad_s = Vector3d(3.0, -2.0, 5.0);
  for (int k = 0; k < 200; ++k) s = VehicleModel(p).step_rk4(s, Vector4d::Zero(), 0.01);
  EXPECT_NEAR(s.q_ned_body.norm(), 1.0, 1e-15);
  EXPECT_GE(s.rotor_speed_rad_s.minCoeff(), 0.0);
}

}  // namespace
}  // namespace quadnav::vehicle
