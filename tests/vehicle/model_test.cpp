// VehicleModel, the precomputed const model the simulator steps (issue 2, item 8): validation at
// construction, the four-rotor kernel equal to the one-rotor one bit for bit, and the fused RK4
// equal to RK4 written out from the derivative.

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/rotor.hpp"
#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Array4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

// A state away from every special case: tilted, moving, rotating, rotors unequal, low enough for
// the ground effect to matter.
VehicleState random_state(std::mt19937_64& gen, const VehicleParams& p) {
  VehicleState s;
  s.position_ned_m = Vector3d(test::uniform(gen, 0.0, 4.0), test::uniform(gen, 0.0, 4.0),
                              test::uniform(gen, -1.0, -0.1));
  s.velocity_body_m_s = Vector3d(test::uniform(gen, -2.0, 2.0), test::uniform(gen, -2.0, 2.0),
                                 test::uniform(gen, -1.0, 1.0));
  s.q_ned_body = test::random_attitude(gen, 0.6);
  s.rate_body_rad_s = Vector3d(test::uniform(gen, -2.0, 2.0), test::uniform(gen, -2.0, 2.0),
                               test::uniform(gen, -1.0, 1.0));
  const double oh = p.hover_rotor_speed_rad_s();
  for (int i = 0; i < 4; ++i) s.rotor_speed_rad_s(i) = oh + test::uniform(gen, -60.0, 60.0);
  return s;
}

Vector4d random_voltages(std::mt19937_64& gen) {
  // Some below 0 and above u_max, to exercise the clamp.
  return Vector4d(test::uniform(gen, -1.0, 13.0), test::uniform(gen, -1.0, 13.0),
                  test::uniform(gen, -1.0, 13.0), test::uniform(gen, -1.0, 13.0));
}

struct Variant {
  ModelFidelity fidelity;
  InflowModel inflow;
  bool ground_effect;
  bool wind_and_wrench;
};

constexpr Variant kVariants[] = {
    {ModelFidelity::kComplete, InflowModel::kNominalThrust, false, false},
    {ModelFidelity::kComplete, InflowModel::kNominalThrust, true, true},
    {ModelFidelity::kComplete, InflowModel::kHoverWeight, true, false},
    {ModelFidelity::kSimplified, InflowModel::kNominalThrust, false, true},
};

VehicleParams params_for(const Variant& variant) {
  VehicleParams p;
  p.fidelity = variant.fidelity;
  p.inflow = variant.inflow;
  p.ground_effect = variant.ground_effect;
  return p;
}

void inputs_for(const Variant& variant, std::mt19937_64& gen, ExternalWrench& wrench,
                VehicleEnvironment& env) {
  wrench = {};
  env = {};
  if (!variant.wind_and_wrench) return;
  wrench.force_body_N = Vector3d(test::uniform(gen, -0.3, 0.3), test::uniform(gen, -0.3, 0.3),
                                 test::uniform(gen, -0.3, 0.3));
  wrench.torque_body_Nm = Vector3d(test::uniform(gen, -0.02, 0.02),
                                   test::uniform(gen, -0.02, 0.02), test::uniform(gen, -0.02, 0.02));
  env.wind_ned_m_s = Vector3d(test::uniform(gen, -2.0, 2.0), test::uniform(gen, -2.0, 2.0),
                              test::uniform(gen, -0.5, 0.5));
  env.floor_z_ned_m = test::uniform(gen, -0.1, 0.1);
}

TEST(VehicleModel, ConstructionValidatesTheParameters) {
  VehicleParams p;
  p.mass_kg = -0.5;
  try {
    const VehicleModel model(p);
    FAIL() << "a negative mass was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("VehicleParams.mass_kg"), std::string::npos) << e.what();
  }
  p = VehicleParams{};
  p.rotor_radius_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(VehicleModel{p}, std::invalid_argument);
  const VehicleParams ok;
  const VehicleModel model(ok);
  EXPECT_EQ(model.params().mass_kg, ok.mass_kg);
}

TEST(VehicleModel, HoldsTheCoefficientsAndGeometryOfTheFreeFunctions) {
  VehicleParams p;
  p.inflow = InflowModel::kHoverWeight;
  p.ground_effect = true;
  p.gear_ratio = 3.5;
  const VehicleModel model(p);
  const RotorCoefficients r = rotor_coefficients(p);
  EXPECT_EQ(model.rotor_coefficients().sigma_a_rho_area, r.sigma_a_rho_area);
  EXPECT_EQ(model.rotor_coefficients().inflow_weight_N, r.inflow_weight_N);
  EXPECT_EQ(model.rotor_coefficients().inflow_b_N_s2, r.inflow_b_N_s2);
  EXPECT_EQ(model.rotor_coefficients().ground_effect, r.ground_effect);
  const MotorCoefficients m = motor_coefficients(p);
  EXPECT_EQ(model.motor_coefficients().inv_tau_1_s, m.inv_tau_1_s);
  EXPECT_EQ(model.motor_coefficients().load_1_rad, m.load_1_rad);
  EXPECT_EQ(model.motor_coefficients().gear_ratio, 3.5);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(model.rotor_position_body_m(i), rotor_position_body_m(p, i)) << i;
  }
}

TEST(VehicleModel, CompleteDerivativeIsCompleteAccelerationsOfItsOwnRotorLoads) {
  // The derivative's in-line four-rotor loads are the logged rotor_forces(), and its body
  // accelerations are complete_accelerations() of them.
  std::mt19937_64 gen(37);
  for (const Variant& variant : kVariants) {
    if (variant.fidelity != ModelFidelity::kComplete) continue;
    const VehicleModel model(params_for(variant));
    for (int k = 0; k < 40; ++k) {
      const VehicleState s = random_state(gen, model.params());
      const Vector4d u = random_voltages(gen);
      ExternalWrench wrench;
      VehicleEnvironment env;
      inputs_for(variant, gen, wrench, env);
      const VehicleStateDerivative d = model.derivative(s, u, wrench, env);
      const BodyAccelerations a = model.complete_accelerations(
          s, model.rotor_forces(s, env), residual_rotor_speed(d.rotor_accel_rad_s2), wrench, env);
      EXPECT_EQ(d.velocity_dot_body_m_s2, a.velocity_dot_body_m_s2) << k;
      EXPECT_EQ(d.rate_dot_body_rad_s2, a.rate_dot_body_rad_s2) << k;
    }
  }
}

TEST(VehicleModel, FourRotorKernelEqualsTheOneRotorKernelBitForBit) {
  std::mt19937_64 gen(41);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const Variant& variant : kVariants) {
    const RotorCoefficients c = rotor_coefficients(params_for(variant));
    for (int k = 0; k < 50; ++k) {
      Array4d omega, hu, hv, hw, height;
      for (int i = 0; i < 4; ++i) {
        omega(i) = test::uniform(gen, -20.0, 400.0);  // negative, fading and full speeds
        hu(i) = test::uniform(gen, -3.0, 3.0);
        hv(i) = test::uniform(gen, -3.0, 3.0);
        hw(i) = test::uniform(gen, -1.0, 1.0);
        height(i) = test::uniform(gen, -0.1, 1.0);  // below the floor, near it, above it
      }
      if (k == 0) {  // stopped rotors in still air: the 0/0 of the inflow
        omega = Array4d(0.0, 0.0, 5.0, 0.0);
        hu(0) = hv(0) = 0.0;
        height(3) = kInf;
      }
      const FourRotorLoads lanes = four_rotor_loads(c, omega, hu, hv, hw, height);
      for (int i = 0; i < 4; ++i) {
        const RotorLoads one = rotor_loads(c, omega(i), Vector3d(hu(i), hv(i), hw(i)), height(i));
        EXPECT_EQ(lanes.thrust_N(i), one.thrust_N) << k << " " << i;
        EXPECT_EQ(lanes.hub_force_u_N(i), one.hub_force_u_N) << k << " " << i;
        EXPECT_EQ(lanes.hub_force_v_N(i), one.hub_force_v_N) << k << " " << i;
        EXPECT_EQ(lanes.drag_torque_N_m(i), one.drag_torque_N_m) << k << " " << i;
        EXPECT_EQ(lanes.rolling_moment_u_N_m(i), one.rolling_moment_u_N_m) << k << " " << i;
        EXPECT_EQ(lanes.rolling_moment_v_N_m(i), one.rolling_moment_v_N_m) << k << " " << i;
        EXPECT_TRUE(std::isfinite(one.thrust_N)) << k << " " << i;
      }
    }
  }
}

TEST(VehicleModel, StepIsClassicalRungeKuttaOnTheDerivative) {
  // RK4 written out from the flat derivative, with the same order of summation: the fused
  // stage updates of step_rk4 must give the same state to round-off.
  std::mt19937_64 gen(43);
  for (const Variant& variant : kVariants) {
    const VehicleModel model(params_for(variant));
    for (int k = 0; k < 20; ++k) {
      const VehicleState s = random_state(gen, model.params());
      const Vector4d u = random_voltages(gen);
      ExternalWrench wrench;
      VehicleEnvironment env;
      inputs_for(variant, gen, wrench, env);
      const double h = test::uniform(gen, 1e-4, 5e-3);
      const StateVector x0 = to_vector(s);
      const StateVector k1 = model.derivative(x0, u, wrench, env);
      const StateVector k2 = model.derivative(StateVector(x0 + 0.5 * h * k1), u, wrench, env);
      const StateVector k3 = model.derivative(StateVector(x0 + 0.5 * h * k2), u, wrench, env);
      const StateVector k4 = model.derivative(StateVector(x0 + h * k3), u, wrench, env);
      StateVector x = x0 + (h / 6.0) * k1;
      x += (h / 3.0) * k2;
      x += (h / 3.0) * k3;
      x += (h / 6.0) * k4;
      VehicleState expected = from_vector(x);
      expected.q_ned_body.normalize();
      expected.rotor_speed_rad_s = expected.rotor_speed_rad_s.cwiseMax(0.0);
      const StateVector got = to_vector(model.step_rk4(s, u, h, wrench, env));
      const StateVector want = to_vector(expected);
      for (int i = 0; i < kStateSize; ++i) {
        EXPECT_NEAR(got(i), want(i), 4e-16 * (1.0 + std::abs(want(i)))) << k << " [" << i << "]";
      }
      EXPECT_GT((want - x0).norm(), 1e-9);  // the step moved the state beyond round-off
    }
  }
}

TEST(VehicleModel, RotationOfANonUnitQuaternionIsThatOfTheUnitOne) {
  // RK4 stages carry non-unit quaternions; the derivative uses R(q / |q|) (computed without a
  // square root), so scaling q changes only q_dot, by the same factor.
  std::mt19937_64 gen(47);
  const VehicleModel model{VehicleParams{}};
  VehicleEnvironment env;
  env.wind_ned_m_s = Vector3d(0.8, -0.4, 0.1);
  for (int k = 0; k < 30; ++k) {
    const VehicleState s = random_state(gen, model.params());
    const Vector4d u = random_voltages(gen);
    VehicleState scaled = s;
    const double f = test::uniform(gen, 0.97, 1.03);
    scaled.q_ned_body.coeffs() *= f;
    const VehicleStateDerivative a = model.derivative(s, u, {}, env);
    const VehicleStateDerivative b = model.derivative(scaled, u, {}, env);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(b.position_dot_ned_m_s(i), a.position_dot_ned_m_s(i), 1e-14) << k;
      EXPECT_NEAR(b.velocity_dot_body_m_s2(i), a.velocity_dot_body_m_s2(i), 1e-12) << k;
      EXPECT_NEAR(b.rate_dot_body_rad_s2(i), a.rate_dot_body_rad_s2(i), 1e-11) << k;
    }
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(b.q_dot(i), f * a.q_dot(i), 1e-15) << k;
    // And R is that of (3-5) for the Euler angles of q.
    const Vector3d e = math::euler_from_quat(s.q_ned_body);
    const Vector3d v_ned = math::dcm_from_euler(e(0), e(1), e(2)) * s.velocity_body_m_s;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(b.position_dot_ned_m_s(i), v_ned(i), 1e-14) << k;
  }
}

TEST(VehicleModel, RejectsNaNVoltageAndBadStep) {
  const VehicleModel model{VehicleParams{}};
  const VehicleState s = test::hover_state(model.params());
  Vector4d u = Vector4d::Constant(5.0);
  u(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)model.derivative(s, u), std::invalid_argument);
  EXPECT_THROW((void)model.step_rk4(s, u, 1e-3), std::invalid_argument);
  EXPECT_THROW((void)model.step_rk4(s, Vector4d::Constant(5.0), 0.0), std::invalid_argument);
  EXPECT_THROW((void)model.step_rk4(s, Vector4d::Constant(5.0),
                                    std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::vehicle
