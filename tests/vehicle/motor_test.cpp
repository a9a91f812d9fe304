#include "quadnav/vehicle/motor.hpp"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "quadnav/vehicle/dynamics.hpp"
#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Vector4d;

TEST(Motor, SteadyStateRoundTripsAndIsAtRest) {
  const VehicleParams p;
  const double omega_max = max_rotor_speed_rad_s(p);
  for (double omega = 0.0; omega <= omega_max; omega += omega_max / 37.0) {
    const double u = motor_voltage_for_rotor_speed(p, omega);
    EXPECT_NEAR(rotor_speed_steady_state(p, u), omega, 1e-12 * (1.0 + omega)) << omega;
    EXPECT_NEAR(rotor_acceleration_rad_s2(p, omega, u), 0.0, 1e-9) << omega;
  }
  EXPECT_NEAR(motor_voltage_for_rotor_speed(p, omega_max), p.motor_voltage_max_V, 1e-9);
}

TEST(Motor, HoverVoltageAndSpeedRangeArePlausible) {
  const VehicleParams p;
  const double u_hover = motor_voltage_for_rotor_speed(p, p.hover_rotor_speed_rad_s());
  const double omega_max = max_rotor_speed_rad_s(p);
  const double thrust_to_weight = 4.0 * p.thrust_factor_N_s2 * omega_max * omega_max /
                                  (p.mass_kg * p.gravity_m_s2);
  std::printf("[ figures  ] tau %.4f s, hover voltage %.3f V, Omega_max %.1f rad/s at %.0f V, "
              "thrust/weight %.2f\n",
              p.motor_time_constant_s(), u_hover, omega_max, p.motor_voltage_max_V,
              thrust_to_weight);
  EXPECT_GT(u_hover, 0.2 * p.motor_voltage_max_V);
  EXPECT_LT(u_hover, 0.8 * p.motor_voltage_max_V);
  EXPECT_GT(thrust_to_weight, 1.5);
}

TEST(Motor, VoltageIsClampedToSupply) {
  const VehicleParams p;
  EXPECT_EQ(rotor_acceleration_rad_s2(p, 200.0, 30.0),
            rotor_acceleration_rad_s2(p, 200.0, p.motor_voltage_max_V));
  EXPECT_EQ(rotor_acceleration_rad_s2(p, 200.0, -3.0), rotor_acceleration_rad_s2(p, 200.0, 0.0));
  EXPECT_EQ(rotor_speed_steady_state(p, 30.0), max_rotor_speed_rad_s(p));
  EXPECT_EQ(rotor_speed_steady_state(p, -1.0), 0.0);
  EXPECT_LT(rotor_acceleration_rad_s2(p, 200.0, 0.0), 0.0);
  EXPECT_EQ(rotor_acceleration_rad_s2(p, 0.0, 0.0), 0.0);
}

TEST(Motor, SmallStepRespondsWithTheLinearisedTimeConstant) {
  // Around Omega_H the pole of (3-40) is 1/tau + 2 d Omega_m0 / (eta r^3 J_t).
  const VehicleParams p;
  const double omega0 = p.hover_rotor_speed_rad_s();
  const double r = p.gear_ratio;
  const double c = p.drag_factor_N_m_s2 / (p.motor_efficiency * r * r * r * p.motor_total_inertia_kg_m2());
  const double tau_eff = 1.0 / (1.0 / p.motor_time_constant_s() + 2.0 * c * r * omega0);
  const double u1 = motor_voltage_for_rotor_speed(p, omega0 + 0.5);
  const double target = rotor_speed_steady_state(p, u1);
  double omega = omega0, t = 0.0;
  const double dt = 1e-5;
  while ((omega - omega0) < (1.0 - std::exp(-1.0)) * (target - omega0)) {
    const double k1 = rotor_acceleration_rad_s2(p, omega, u1);
    const double k2 = rotor_acceleration_rad_s2(p, omega + 0.5 * dt * k1, u1);
    const double k3 = rotor_acceleration_rad_s2(p, omega + 0.5 * dt * k2, u1);
    const double k4 = rotor_acceleration_rad_s2(p, omega + dt * k3, u1);
    omega += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    t += dt;
  }
  std::printf("[ figures  ] hover small-step time constant %.4f s (tau %.4f s)\n", t,
              p.motor_time_constant_s());
  EXPECT_NEAR(t / tau_eff, 1.0, 0.01);
}

TEST(Motor, LinearisedLawIsExactAtTheOperatingPointAndQuadraticAway) {
  const VehicleParams p;
  const double omega0 = p.hover_rotor_speed_rad_s();
  EXPECT_NEAR(motor_voltage_linearised(p, omega0, omega0), motor_voltage_for_rotor_speed(p, omega0),
              1e-12);
  // u_exact - u_lin = k_m tau c (Omega_m - Omega_m0)^2 with c = d / (eta r^3 J_t).
  const double r = p.gear_ratio;
  const double c = p.drag_factor_N_m_s2 / (p.motor_efficiency * r * r * r * p.motor_total_inertia_kg_m2());
  for (double delta : {-50.0, -5.0, 3.0, 40.0}) {
    const double omega = omega0 + delta;
    const double gap = motor_voltage_for_rotor_speed(p, omega) -
                       motor_voltage_linearised(p, omega, omega0);
    const double expected = p.motor_torque_constant_N_m_A * p.motor_time_constant_s() * c *
                            (r * delta) * (r * delta);
    EXPECT_NEAR(gap / expected, 1.0, 1e-9) << delta;
  }
}

TEST(Motor, InversionRoundTripsFeasibleInputs) {
  const VehicleParams p;
  const double mg = p.mass_kg * p.gravity_m_s2;
  std::mt19937_64 gen(20080101);
  int checked = 0;
  for (int k = 0; k < 400; ++k) {
    const Vector4d U(test::uniform(gen, 0.3, 2.0) * mg, test::uniform(gen, -0.8, 0.8),
                     test::uniform(gen, -0.8, 0.8), test::uniform(gen, -0.02, 0.02));
    const MotorInversion inv = motor_inversion(p, U);
    const Vector4d sq = rotor_speeds_squared_from_inputs(p, U);
    const double omega_max = max_rotor_speed_rad_s(p);
    const bool feasible = sq.minCoeff() >= 0.0 && sq.maxCoeff() <= omega_max * omega_max;
    EXPECT_EQ(inv.any_saturated(), !feasible) << k;
    if (!feasible) continue;
    ++checked;
    Vector4d omega;
    for (int i = 0; i < 4; ++i) omega(i) = rotor_speed_steady_state(p, inv.voltage_V(i));
    const Vector4d back = inputs_from_rotor_speeds(p, omega);  // (3-37)
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(back(i), U(i), 1e-9 * (1.0 + std::abs(U(i)))) << k;
  }
  EXPECT_GT(checked, 200);
}

TEST(Motor, YawColumnOfTheInversionUsesTheDragFactor) {
  // (3-44) prints 1/(4b) in the U4 column; with it, U4 would come back b/d = 41.7 times too big.
  const VehicleParams p;
  const double omega_h = p.hover_rotor_speed_rad_s();
  const Vector4d U(4.0 * p.weight_per_rotor_N(), 0.0, 0.0, 0.01);
  const Vector4d sq = rotor_speeds_squared_from_inputs(p, U);
  const double dq = 0.01 / (4.0 * p.drag_factor_N_m_s2);
  EXPECT_NEAR(sq(0), omega_h * omega_h - dq, 1e-8);
  EXPECT_NEAR(sq(1), omega_h * omega_h + dq, 1e-8);
  EXPECT_NEAR(sq(2), omega_h * omega_h - dq, 1e-8);
  EXPECT_NEAR(sq(3), omega_h * omega_h + dq, 1e-8);
}

TEST(Motor, InversionReportsSaturationPerMotor) {
  const VehicleParams p;
  // No thrust but a roll request: rotor 2 would need Omega^2 < 0.
  const MotorInversion low = motor_inversion(p, Vector4d(0.0, 0.2, 0.0, 0.0));
  EXPECT_FALSE(low.saturated[0]);
  EXPECT_TRUE(low.saturated[1]);
  EXPECT_FALSE(low.saturated[2]);
  EXPECT_FALSE(low.saturated[3]);
  EXPECT_LT(low.rotor_speed_sq_rad2_s2(1), 0.0);
  EXPECT_EQ(low.rotor_speed_rad_s(1), 0.0);
  EXPECT_EQ(low.voltage_V(1), 0.0);
  EXPECT_GT(low.voltage_V(3), 0.0);
  // Far more thrust than the supply gives: every motor at u_max.
  const MotorInversion high = motor_inversion(p, Vector4d(100.0, 0.0, 0.0, 0.0));
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(high.saturated[static_cast<std::size_t>(i)]);
    EXPECT_EQ(high.voltage_V(i), p.motor_voltage_max_V);
  }
}

TEST(Motor, LinearisedInversionMatchesExactAtHover) {
  const VehicleParams p;
  const Vector4d U(4.0 * p.weight_per_rotor_N(), 0.0, 0.0, 0.0);
  const MotorInversion exact = motor_inversion(p, U);
  const MotorInversion lin = motor_inversion(p, U, VoltageLaw::kLinearised);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(lin.voltage_V(i), exact.voltage_V(i), 1e-12);
  // Away from the operating point the linearised law under-estimates the voltage (the load is
  // convex in Omega_m), so the rotors settle below the request.
  const MotorInversion lin_far = motor_inversion(p, 1.5 * U, VoltageLaw::kLinearised);
  const MotorInversion exact_far = motor_inversion(p, 1.5 * U);
  EXPECT_LT(lin_far.voltage_V(0), exact_far.voltage_V(0));
}

}  // namespace
}  // namespace quadnav::vehicle

namespace quadnav::vehicle {
namespace {

TEST(Motor, PrecomputedCoefficientsGiveTheSameAcceleration) {
  VehicleParams p;
  p.motor_efficiency = 0.8;
  p.gear_ratio = 3.5;
  const MotorCoefficients c = motor_coefficients(p);
  for (double omega : {0.0, 50.0, 203.7, 390.0}) {
    for (double u : {-1.0, 0.0, 4.85, 11.0, 20.0}) {
      const double a = rotor_acceleration_rad_s2(p, omega, u);
      EXPECT_NEAR(rotor_acceleration_rad_s2(c, omega, u), a, 1e-12 * (1.0 + std::abs(a)));
    }
  }
  // The derivative uses the same motor model.
  VehicleState s;
  s.rotor_speed_rad_s = Eigen::Vector4d(0.0, 100.0, 200.0, 300.0);
  const Eigen::Vector4d u(0.0, 3.0, 6.0, 30.0);
  const VehicleStateDerivative d = VehicleModel(p).derivative(s, u);
  for (int i = 0; i < 4; ++i) {
    const double a = rotor_acceleration_rad_s2(p, s.rotor_speed_rad_s(i), u(i));
    EXPECT_NEAR(d.rotor_accel_rad_s2(i), a, 1e-12 * (1.0 + std::abs(a)));
  }
}

}  // namespace
}  // namespace quadnav::vehicle
