// Integrator checks: conservation laws, free fall, and the order of convergence of step_rk4.

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

VehicleParams no_drag(VehicleParams p) {
  p.drag_coefficient_x = p.drag_coefficient_y = p.drag_coefficient_z = 0.0;
  return p;
}

TEST(Integration, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  VehicleParams p = no_drag(VehicleParams{});
  p.gravity_m_s2 = 0.0;
  p.rotor_inertia_kg_m2 = 0.0;
  p.inertia_xx_kg_m2 = 6.0e-3;  // unequal, so that the motion is not a plain spin
  p.inertia_yy_kg_m2 = 8.0e-3;
  p.inertia_zz_kg_m2 = 1.1e-2;
  p.validate();
  const Vector3d J(p.inertia_xx_kg_m2, p.inertia_yy_kg_m2, p.inertia_zz_kg_m2);
  VehicleState s;
  s.q_ned_body = math::quat_from_euler(0.2, -0.1, 0.4);
  s.rate_body_rad_s = Vector3d(1.5, -1.2, 2.0);
  auto momentum = [&](const VehicleState& x) {
    return Vector3d(x.q_ned_body.toRotationMatrix() * J.cwiseProduct(x.rate_body_rad_s));
  };
  auto energy = [&](const VehicleState& x) {
    return 0.5 * x.rate_body_rad_s.dot(J.cwiseProduct(x.rate_body_rad_s));
  };
  const Vector3d h0 = momentum(s);
  const double e0 = energy(s);
  const Vector3d w0 = s.rate_body_rad_s;
  double worst_h = 0.0, worst_e = 0.0;
  const VehicleModel model(p);
  for (int k = 0; k < 10000; ++k) {  // 10 s at 1 kHz
    s = model.step_rk4(s, Vector4d::Zero(), 1e-3);
    worst_h = std::max(worst_h, (momentum(s) - h0).norm() / h0.norm());
    worst_e = std::max(worst_e, std::abs(energy(s) - e0) / e0);
  }
  std::printf("[ figures  ] torque-free 10 s @ 1 kHz: max |dH|/|H| %.2e, max |dE|/E %.2e\n",
              worst_h, worst_e);
  EXPECT_LT(worst_h, 1e-9);
  EXPECT_LT(worst_e, 1e-9);
  EXPECT_GT((s.rate_body_rad_s - w0).norm(), 0.1);  // the body rates did move (not trivial)
  EXPECT_EQ(s.position_ned_m, Vector3d::Zero());
}

TEST(Integration, FreeFallFromRestMatchesHalfGTSquared) {
  const VehicleParams p = no_drag(VehicleParams{});
  for (const Eigen::Quaterniond& q :
       {Eigen::Quaterniond(1, 0, 0, 0), math::quat_from_euler(0.5, -0.7, 2.0)}) {
    VehicleState s;
    s.q_ned_body = q;
    const VehicleModel model(p);
    for (int k = 0; k < 2000; ++k) s = model.step_rk4(s, Vector4d::Zero(), 1e-3);
    const double t = 2.0;
    const double z = 0.5 * p.gravity_m_s2 * t * t;
    EXPECT_NEAR(s.position_ned_m.z() / z, 1.0, 1e-9);
    EXPECT_NEAR(s.position_ned_m.x(), 0.0, 1e-9 * z);
    EXPECT_NEAR(s.position_ned_m.y(), 0.0, 1e-9 * z);
    const Vector3d v_ned = s.q_ned_body.toRotationMatrix() * s.velocity_body_m_s;
    EXPECT_NEAR(v_ned.z() / (p.gravity_m_s2 * t), 1.0, 1e-9);
    EXPECT_EQ(s.rotor_speed_rad_s, Vector4d::Zero());
  }
}

TEST(Integration, RungeKuttaConvergesAtFourthOrder) {
  for (ModelFidelity fidelity : {ModelFidelity::kComplete, ModelFidelity::kSimplified}) {
    VehicleParams p;
    p.fidelity = fidelity;
    VehicleState s0 = test::hover_state(p);
    s0.q_ned_body = math::quat_from_euler(0.1, -0.05, 0.3);
    s0.velocity_body_m_s = Vector3d(1.0, 0.6, -0.4);
    s0.rate_body_rad_s = Vector3d(0.3, -0.2, 0.15);
    const double oh = p.hover_rotor_speed_rad_s();
    s0.rotor_speed_rad_s = Vector4d(oh - 15.0, oh + 5.0, oh + 10.0, oh - 5.0);
    const Vector4d u = test::steady_voltages(p, Vector4d(oh + 8.0, oh - 6.0, oh, oh + 3.0));
    const double horizon = 0.4;
    double min_abs_velocity = 1e9;  // along the reference path
    const VehicleModel model(p);
    auto run = [&](int steps) {
      VehicleState s = s0;
      for (int k = 0; k < steps; ++k) {
        s = model.step_rk4(s, u, horizon / steps);
        if (steps > 1000) {
          min_abs_velocity = std::min(min_abs_velocity, s.velocity_body_m_s.cwiseAbs().minCoeff());
          for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(s.velocity_body_m_s(i) > 0.0, s0.velocity_body_m_s(i) > 0.0) << i;
          }
        }
      }
      return to_vector(s);
    };
    const StateVector reference = run(1280);
    const double e1 = (run(20) - reference).norm();
    const double e2 = (run(40) - reference).norm();
    const double e3 = (run(80) - reference).norm();
    std::printf("[ figures  ] RK4 (fidelity %d): errors %.3e %.3e %.3e, ratios %.2f %.2f\n",
                static_cast<int>(fidelity), e1, e2, e3, e1 / e2, e2 / e3);
    EXPECT_GT(e1 / e2, 13.0);
    EXPECT_LT(e1 / e2, 19.0);
    EXPECT_GT(e2 / e3, 13.0);
    EXPECT_LT(e2 / e3, 19.0);
    // The state moved enough for the check to mean something; no velocity component crossed
    // zero on the way (checked in run: u|u| is only C1 there).
    const VehicleState end = from_vector(reference);
    EXPECT_GT((end.velocity_body_m_s - s0.velocity_body_m_s).norm(), 0.05);
    EXPECT_GT(min_abs_velocity, 0.0);
  }
}

}  // namespace
}  // namespace quadnav::vehicle
