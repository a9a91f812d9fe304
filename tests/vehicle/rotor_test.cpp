#include "quadnav/vehicle/rotor.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Speed at which the blade-element thrust in hover equals W_prop, by bisection.
double bet_hover_speed(const VehicleParams& p) {
  double lo = 150.0, hi = 260.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (rotor_loads(p, mid, Vector3d::Zero()).thrust_N < p.weight_per_rotor_N() ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(Rotor, HoverNumbersOfTheBrief) {
  for (InflowModel inflow : {InflowModel::kNominalThrust, InflowModel::kHoverWeight}) {
    VehicleParams p;
    p.inflow = inflow;
    const double omega_h = p.hover_rotor_speed_rad_s();
    const RotorLoads L = rotor_loads(p, omega_h, Vector3d::Zero());
    const double b_thrust = p.thrust_factor_N_s2 * omega_h * omega_h;
    const double d_torque = p.drag_factor_N_m_s2 * omega_h * omega_h;
    std::printf("[ figures  ] inflow %d: lambda %.5f, T_BET %.5f N vs b Omega_H^2 %.5f N (%+.2f %%),"
                " M_Q %.6f N m vs d Omega_H^2 %.6f N m (%+.2f %%)\n",
                static_cast<int>(inflow), L.inflow_ratio, L.thrust_N, b_thrust,
                100.0 * (L.thrust_N / b_thrust - 1.0), L.drag_torque_N_m, d_torque,
                100.0 * (L.drag_torque_N_m / d_torque - 1.0));
    EXPECT_NEAR(L.inflow_ratio, 0.0872, 5e-4);
    EXPECT_NEAR(L.thrust_N, 1.32, 0.01);
    EXPECT_NEAR(L.thrust_N / p.weight_per_rotor_N(), 1.0, 0.02);
    EXPECT_NEAR(L.drag_torque_N_m, 0.0311, 2e-4);
    EXPECT_NEAR(L.drag_torque_N_m / d_torque, 1.0, 0.01);
    EXPECT_NEAR(b_thrust, p.weight_per_rotor_N(), 1e-12);
    EXPECT_EQ(L.advance_ratio, 0.0);
    EXPECT_EQ(L.hub_force_u_N, 0.0);
    EXPECT_EQ(L.rolling_moment_u_N_m, 0.0);
  }
}

TEST(Rotor, BladeElementHoverSpeedIsOmegaH) {
  for (InflowModel inflow : {InflowModel::kNominalThrust, InflowModel::kHoverWeight}) {
    VehicleParams p;
    p.inflow = inflow;
    const double omega = bet_hover_speed(p);
    std::printf("[ figures  ] inflow %d: BET thrust = m g / 4 at %.3f rad/s (Omega_H %.3f, %+.2f %%)\n",
                static_cast<int>(inflow), omega, p.hover_rotor_speed_rad_s(),
                100.0 * (omega / p.hover_rotor_speed_rad_s() - 1.0));
    EXPECT_NEAR(omega / 203.74, 1.0, 0.01);
  }
}

TEST(Rotor, NominalThrustInflowKeepsHoverLoadsProportionalToSpeedSquared) {
  const VehicleParams p;
  const double omega_h = p.hover_rotor_speed_rad_s();
  const RotorLoads ref = rotor_loads(p, omega_h, Vector3d::Zero());
  for (double omega = p.rotor_fade_speed_rad_s; omega < 450.0; omega *= 1.3) {
    const RotorLoads L = rotor_loads(p, omega, Vector3d::Zero());
    const double k = (omega / omega_h) * (omega / omega_h);
    EXPECT_NEAR(L.thrust_N / (k * ref.thrust_N), 1.0, 1e-12) << omega;
    EXPECT_NEAR(L.drag_torque_N_m / (k * ref.drag_torque_N_m), 1.0, 1e-12) << omega;
    EXPECT_NEAR(L.inflow_ratio, ref.inflow_ratio, 1e-12) << omega;
  }
}

TEST(Rotor, HoverWeightInflowTurnsThrustNegativeAtLowSpeed) {
  // The nomenclature's v_i (fixed at the hover weight) is only right near Omega_H; documented in
  // docs/model.md as the reason for the kNominalThrust default.
  VehicleParams thesis;
  thesis.inflow = InflowModel::kHoverWeight;
  EXPECT_LT(rotor_loads(thesis, 100.0, Vector3d::Zero()).thrust_N, 0.0);
  EXPECT_LT(rotor_loads(thesis, 90.0, Vector3d::Zero()).drag_torque_N_m, 0.0);
  const VehicleParams ours;
  EXPECT_GT(rotor_loads(ours, 100.0, Vector3d::Zero()).thrust_N, 0.0);
  EXPECT_GT(rotor_loads(ours, 90.0, Vector3d::Zero()).drag_torque_N_m, 0.0);
}

TEST(Rotor, LoadsGoToZeroSmoothlyAsSpeedGoesToZero) {
  for (InflowModel inflow : {InflowModel::kNominalThrust, InflowModel::kHoverWeight}) {
    VehicleParams p;
    p.inflow = inflow;
    const Vector3d v(3.0, -1.0, 0.5);
    const RotorLoads zero = rotor_loads(p, 0.0, v);
    const RotorLoads negative = rotor_loads(p, -5.0, v);
    for (const RotorLoads& L : {zero, negative}) {
      EXPECT_EQ(L.thrust_N, 0.0);
      EXPECT_EQ(L.hub_force_u_N, 0.0);
      EXPECT_EQ(L.hub_force_v_N, 0.0);
      EXPECT_EQ(L.drag_torque_N_m, 0.0);
      EXPECT_EQ(L.rolling_moment_u_N_m, 0.0);
      EXPECT_EQ(L.rolling_moment_v_N_m, 0.0);
    }
    // Finite all the way down, and (once well inside the fade) halving at least with Omega.
    double previous = std::abs(rotor_loads(p, p.rotor_fade_speed_rad_s / 8.0, v).thrust_N);
    for (double omega = p.rotor_fade_speed_rad_s / 16.0; omega > 1e-12; omega /= 2.0) {
      const RotorLoads L = rotor_loads(p, omega, v);
      EXPECT_TRUE(std::isfinite(L.thrust_N) && std::isfinite(L.drag_torque_N_m) &&
                  std::isfinite(L.hub_force_u_N) && std::isfinite(L.rolling_moment_v_N_m));
      EXPECT_LE(std::abs(L.thrust_N), previous / 2.0 + 1e-300) << omega;
      previous = std::abs(L.thrust_N);
    }
    // C1 at the fade speed: one-sided slopes agree.
    const double f = p.rotor_fade_speed_rad_s, h = 1e-5;
    const double below = (rotor_loads(p, f, v).thrust_N - rotor_loads(p, f - h, v).thrust_N) / h;
    const double above = (rotor_loads(p, f + h, v).thrust_N - rotor_loads(p, f, v).thrust_N) / h;
    EXPECT_NEAR(below, above, 1e-3 * (std::abs(above) + 1e-3));
  }
}

TEST(Rotor, HubForceAndRollingMomentVanishWithoutHorizontalVelocity) {
  const VehicleParams p;
  for (double w : {-2.0, 0.0, 1.5}) {
    const RotorLoads L = rotor_loads(p, 220.0, Vector3d(0.0, 0.0, w));
    EXPECT_EQ(L.hub_force_u_N, 0.0);
    EXPECT_EQ(L.hub_force_v_N, 0.0);
    EXPECT_EQ(L.rolling_moment_u_N_m, 0.0);
    EXPECT_EQ(L.rolling_moment_v_N_m, 0.0);
    EXPECT_EQ(L.advance_ratio, 0.0);
  }
}

TEST(Rotor, HubForceAndRollingMomentPointAlongTheHorizontalVelocity) {
  const VehicleParams p;
  const double omega = p.hover_rotor_speed_rad_s();
  const Vector3d v(1.2, -0.7, 0.0);
  const RotorLoads L = rotor_loads(p, omega, v);
  // H opposes the motion: the body feels -H, so H itself points along +V_h.
  EXPECT_GT(L.hub_force_u_N, 0.0);
  EXPECT_LT(L.hub_force_v_N, 0.0);
  EXPECT_NEAR(L.hub_force_u_N * v.y() - L.hub_force_v_N * v.x(), 0.0, 1e-15);
  EXPECT_NEAR(L.rolling_moment_u_N_m * v.y() - L.rolling_moment_v_N_m * v.x(), 0.0, 1e-15);
  EXPECT_GT(L.rolling_moment_u_N_m, 0.0);
  EXPECT_NEAR(L.advance_ratio, v.norm() / (omega * p.rotor_radius_m), 1e-15);
  // (3-9): C_H / (sigma a) = mu C_d / (4 a) + lambda mu (theta_0 - theta_tw / 2) / 4, from the
  // coefficients the rotor reports.
  const double sa = p.solidity() * p.lift_slope_per_rad;
  const double tip = omega * p.rotor_radius_m;
  const double mu = L.advance_ratio, lambda = L.inflow_ratio;
  const double ch = sa * (mu * p.blade_drag_coefficient / (4.0 * p.lift_slope_per_rad) +
                          0.25 * lambda * mu * (p.blade_pitch_rad - 0.5 * p.blade_twist_rad));
  const double h = ch * p.air_density_kg_m3 * p.disk_area_m2() * tip * tip;
  EXPECT_NEAR(std::hypot(L.hub_force_u_N, L.hub_force_v_N), h, 1e-12 * h);
  // (3-7) with the same mu, lambda.
  const double ct = sa * ((1.0 / 6.0 + mu * mu / 4.0) * p.blade_pitch_rad -
                          (1.0 + mu * mu) * p.blade_twist_rad / 8.0 - lambda / 4.0);
  EXPECT_NEAR(L.thrust_N, ct * p.air_density_kg_m3 * p.disk_area_m2() * tip * tip, 1e-12);
  // (3-11), (3-13).
  const double cq = sa * ((1.0 + mu * mu) * p.blade_drag_coefficient / (8.0 * p.lift_slope_per_rad) +
                          lambda * (p.blade_pitch_rad / 6.0 - p.blade_twist_rad / 8.0 - lambda / 4.0));
  const double cr = sa * mu * (p.blade_pitch_rad / 6.0 - p.blade_twist_rad / 8.0 - lambda / 8.0);
  const double scale = p.air_density_kg_m3 * p.disk_area_m2() * tip * tip * p.rotor_radius_m;
  EXPECT_NEAR(L.drag_torque_N_m, cq * scale, 1e-13);
  EXPECT_NEAR(std::hypot(L.rolling_moment_u_N_m, L.rolling_moment_v_N_m), cr * scale, 1e-13);
}

TEST(Rotor, InducedVelocitySolvesTheMomentumEquation) {
  // Nomenclature v_i is the root of v^4 + V^2 v^2 = (W / (2 rho A))^2.
  VehicleParams p;
  p.inflow = InflowModel::kHoverWeight;
  const double c = p.weight_per_rotor_N() / (2.0 * p.air_density_kg_m3 * p.disk_area_m2());
  for (double speed : {0.0, 0.1, 1.0, 3.0, 10.0, 100.0}) {
    const double vi = induced_velocity_m_s(p, 200.0, speed * speed);
    EXPECT_NEAR((vi * vi * vi * vi + speed * speed * vi * vi) / (c * c), 1.0, 1e-12) << speed;
  }
  EXPECT_NEAR(induced_velocity_m_s(p, 200.0, 0.0), p.hover_induced_velocity_m_s(), 1e-15);
}

TEST(Rotor, DescendingHubSeesLessInflowAndMoreThrust) {
  const VehicleParams p;
  const double omega = p.hover_rotor_speed_rad_s();
  const RotorLoads hover = rotor_loads(p, omega, Vector3d::Zero());
  const RotorLoads descend = rotor_loads(p, omega, Vector3d(0.0, 0.0, 0.5));  // w > 0: down
  const RotorLoads climb = rotor_loads(p, omega, Vector3d(0.0, 0.0, -0.5));
  EXPECT_NEAR(descend.inflow_ratio, hover.inflow_ratio - 0.5 / (omega * p.rotor_radius_m), 1e-15);
  EXPECT_NEAR(climb.inflow_ratio, hover.inflow_ratio + 0.5 / (omega * p.rotor_radius_m), 1e-15);
  EXPECT_GT(descend.thrust_N, hover.thrust_N);
  EXPECT_LT(climb.thrust_N, hover.thrust_N);
}

TEST(Rotor, GroundEffectAgreesWithCheesemanAndStaysFinite) {
  VehicleParams p;
  const double omega = p.hover_rotor_speed_rad_s();
  const double radius = p.rotor_radius_m;
  const double oge = rotor_loads(p, omega, Vector3d::Zero(), 0.1).thrust_N;  // option off
  EXPECT_EQ(oge, rotor_loads(p, omega, Vector3d::Zero(), kInf).thrust_N);
  p.ground_effect = true;
  EXPECT_EQ(rotor_loads(p, omega, Vector3d::Zero(), kInf).thrust_N, oge);
  EXPECT_NEAR(rotor_loads(p, omega, Vector3d::Zero(), 20.0 * radius).thrust_N / oge, 1.0, 1e-3);
  double previous = oge;
  for (double ratio : {3.0, 2.0, 1.5, 1.0, 0.75, 0.5}) {
    const double t = rotor_loads(p, omega, Vector3d::Zero(), ratio * radius).thrust_N;
    const double cheeseman = 1.0 / (1.0 - 1.0 / (16.0 * ratio * ratio));  // (3-24)
    std::printf("[ figures  ] z/R %.2f: T_IGE/T_OGE %.4f (BET, 3-27) vs %.4f (3-24)\n", ratio,
                t / oge, cheeseman);
    EXPECT_NEAR((t / oge) / cheeseman, 1.0, 0.03) << ratio;
    EXPECT_GT(t, previous);
    previous = t;
  }
  // Floor on z/R: at, below and far below the floor, the value at z = 0.5 R.
  const double at_min = rotor_loads(p, omega, Vector3d::Zero(), 0.5 * radius).thrust_N;
  for (double z : {0.0, -0.3, -1e9}) {
    EXPECT_EQ(rotor_loads(p, omega, Vector3d::Zero(), z).thrust_N, at_min) << z;
  }
}

}  // namespace
}  // namespace quadnav::vehicle

namespace quadnav::vehicle {
namespace {

TEST(Rotor, PrecomputedCoefficientsGiveIdenticalLoads) {
  for (InflowModel inflow : {InflowModel::kNominalThrust, InflowModel::kHoverWeight}) {
    VehicleParams p;
    p.inflow = inflow;
    p.ground_effect = true;
    const RotorCoefficients c = rotor_coefficients(p);
    const Eigen::Vector3d v(0.7, -1.1, 0.3);
    const RotorLoads a = rotor_loads(p, 190.0, v, 0.2);
    const RotorLoads b = rotor_loads(c, 190.0, v, 0.2);
    EXPECT_EQ(a.thrust_N, b.thrust_N);
    EXPECT_EQ(a.hub_force_v_N, b.hub_force_v_N);
    EXPECT_EQ(a.drag_torque_N_m, b.drag_torque_N_m);
    EXPECT_EQ(a.rolling_moment_u_N_m, b.rolling_moment_u_N_m);
    EXPECT_GT(a.induced_velocity_change_m_s, 0.0);
  }
}

}  // namespace
}  // namespace quadnav::vehicle
