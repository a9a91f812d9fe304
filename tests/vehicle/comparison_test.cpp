// Complete vs simplified model on the same input (App. E: "the complex model is more damped").
// Both models start from the same disturbed hover and fly under the same attitude-hold law,
// written here; the law commands U1..U4 and goes through the motor inversion (3-44) to voltages.

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "test_util.hpp"

namespace quadnav::vehicle {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;

struct Gains {
  double kp{9.0};   // [1/s^2]
  double kd{1.5};   // [1/s]
  double kp_yaw{4.0};
  double kd_yaw{2.0};
};

// PD attitude hold to level, heading 0, with the thrust that holds the weight at this tilt.
Vector4d attitude_hold_voltages(const VehicleParams& p, const VehicleState& s, const Gains& k) {
  const Vector3d e = euler_rad(s);
  const Vector3d& w = s.rate_body_rad_s;
  const double l = p.arm_length_m;
  const Vector4d U(p.mass_kg * p.gravity_m_s2 / (std::cos(e(0)) * std::cos(e(1))),
                   p.inertia_xx_kg_m2 / l * (-k.kp * e(0) - k.kd * w(0)),
                   p.inertia_yy_kg_m2 / l * (-k.kp * e(1) - k.kd * w(1)),
                   p.inertia_zz_kg_m2 * (-k.kp_yaw * e(2) - k.kd_yaw * w(2)));
  return motor_inversion(p, U).voltage_V;
}

struct Flight {
  VehicleState end;
  double speed_at_1s_m_s{0.0};                          // horizontal NED speed at t = 1 s
  double time_to_half_speed_s{-1.0};                    // first time below half the start speed
  double roll_total_variation_rad{0.0};                 // sum |d phi|: phi0 for a monotone decay
  double roll_overshoot_rad{0.0};                       // -min phi over the first 1.5 s
  double min_speed_ratio{1e9};                          // min over the run of speed / start speed
};

double horizontal_speed(const VehicleState& s) {
  const Vector3d v = s.q_ned_body.toRotationMatrix() * s.velocity_body_m_s;
  return std::hypot(v.x(), v.y());
}

Flight fly(ModelFidelity fidelity, const VehicleState& start, double duration_s, const Gains& k) {
  VehicleParams p;
  p.fidelity = fidelity;
  const VehicleModel model(p);
  VehicleState s = start;
  const double dt = 1e-3;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  const double v0 = horizontal_speed(start);
  Flight f;
  double phi_prev = euler_rad(s)(0);
  for (int i = 1; i <= steps; ++i) {
    s = model.step_rk4(s, attitude_hold_voltages(p, s, k), dt);
    const double t = i * dt;
    const double phi = euler_rad(s)(0);
    f.roll_total_variation_rad += std::abs(phi - phi_prev);
    phi_prev = phi;
    if (t <= 1.5) f.roll_overshoot_rad = std::max(f.roll_overshoot_rad, -phi);
    const double v = horizontal_speed(s);
    if (i == 1000) f.speed_at_1s_m_s = v;
    if (v0 > 0.0) {
      f.min_speed_ratio = std::min(f.min_speed_ratio, v / v0);
      if (f.time_to_half_speed_s < 0.0 && v < 0.5 * v0) f.time_to_half_speed_s = t;
    }
  }
  f.end = s;
  return f;
}

VehicleState steady_hover() {
  const VehicleParams p;
  return test::hover_state(p);
}

TEST(Comparison, CompleteModelDampsForwardVelocity) {
  // Hub forces (3-8) oppose the motion and, acting above the CoG, tilt the thrust back: the
  // complete model has speed stability; the simplified one keeps its speed.
  VehicleState start = steady_hover();
  start.velocity_body_m_s = Vector3d(1.0, 0.0, 0.0);
  const Gains k;
  const Flight complete = fly(ModelFidelity::kComplete, start, 4.0, k);
  const Flight simplified = fly(ModelFidelity::kSimplified, start, 4.0, k);
  std::printf("[ figures  ] forward 1 m/s under attitude hold: speed at 1 s complete %.3f, "
              "simplified %.3f m/s; half speed after %.3f s (complete), %s (simplified)\n",
              complete.speed_at_1s_m_s, simplified.speed_at_1s_m_s, complete.time_to_half_speed_s,
              simplified.time_to_half_speed_s < 0.0 ? "never in 4 s" : "?");
  EXPECT_NEAR(simplified.min_speed_ratio, 1.0, 1e-9);  // nothing in (3-29...3-34) slows it
  EXPECT_LT(simplified.time_to_half_speed_s, 0.0);
  EXPECT_GT(complete.time_to_half_speed_s, 0.5);
  EXPECT_LT(complete.time_to_half_speed_s, 2.0);
  EXPECT_LT(complete.speed_at_1s_m_s, 0.8 * simplified.speed_at_1s_m_s);
}

TEST(Comparison, CompleteModelDampsAnAttitudeOscillation) {
  // Rotor inflow damping: a rolling body moves one rotor down (more thrust) and the other up.
  VehicleState start = steady_hover();
  start.q_ned_body = math::quat_from_euler(0.2, 0.0, 0.0);
  const Gains k;
  const Flight complete = fly(ModelFidelity::kComplete, start, 4.0, k);
  const Flight simplified = fly(ModelFidelity::kSimplified, start, 4.0, k);
  std::printf("[ figures  ] roll 0.2 rad, PD kp %.1f kd %.1f, 4 s: roll total variation complete "
              "%.3f, simplified %.3f rad (ratio %.2f); overshoot in 1.5 s %.4f vs %.4f rad\n",
              k.kp, k.kd, complete.roll_total_variation_rad, simplified.roll_total_variation_rad,
              simplified.roll_total_variation_rad / complete.roll_total_variation_rad,
              complete.roll_overshoot_rad, simplified.roll_overshoot_rad);
  EXPECT_GT(simplified.roll_total_variation_rad, 2.0 * complete.roll_total_variation_rad);
  EXPECT_GT(simplified.roll_overshoot_rad, 0.4 * 0.2);
  EXPECT_LT(complete.roll_overshoot_rad, 0.05 * 0.2);
}

}  // namespace
}  // namespace quadnav::vehicle
