// The cascade against a plant written in the test (test_plant.hpp), not the vehicle module.

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>

#include <gtest/gtest.h>

#include "quadnav/control/controller.hpp"
#include "quadnav/math/rotation.hpp"
#include "test_plant.hpp"

namespace quadnav::control {
namespace {

using math::deg_to_rad;
using testing::Plant;
using testing::PlantParams;

constexpr double kControlDt = 0.01;  // App. A-1
constexpr int kPhysicsSubsteps = 10;  // 1 kHz plant

struct RunStats {
  NavState final_state;
  double max_position_error_m{0.0};   // over the whole run
  double max_tilt_rad{0.0};
  double settle_time_s{0.0};          // last time |position error| > band
  double max_climb_overshoot_m{0.0};  // how far above z_d the vehicle went
  int saturated_steps{0};             // steps with a motor saturated in the mixer
  int altitude_clipped_steps{0};      // steps with r1 at its limit
};

// Closed loop: controller at 100 Hz on the true state, zero-order hold, RK4 plant at 1 kHz,
// the plant driven by what the rotor commands deliver (U_achieved).
RunStats fly(CascadedController& controller, Plant& plant,
             const std::function<Reference(double)>& reference, double duration_s,
             double band_m) {
  RunStats stats;
  const int steps = static_cast<int>(std::lround(duration_s / kControlDt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * kControlDt;
    const Reference ref = reference(t);
    const NavState s = plant.nav_state();
    const ControllerOutput out = controller.update(s, ref, kControlDt);
    if (std::any_of(out.saturated.begin(), out.saturated.end(), [](bool b) { return b; })) {
      ++stats.saturated_steps;
    }
    if (controller.pid(Loop::kZ).output_clipped()) ++stats.altitude_clipped_steps;
    for (int j = 0; j < kPhysicsSubsteps; ++j) {
      plant.step(out.U_achieved, kControlDt / kPhysicsSubsteps);
    }
    const NavState n = plant.nav_state();
    const Reference ref_next = reference(t + kControlDt);
    const double err = (n.position_ned_m - ref_next.position_ned_m).norm();
    stats.max_position_error_m = std::max(stats.max_position_error_m, err);
    stats.max_tilt_rad = std::max(
        stats.max_tilt_rad, std::acos(std::cos(n.euler_rad(0)) * std::cos(n.euler_rad(1))));
    stats.max_climb_overshoot_m =
        std::max(stats.max_climb_overshoot_m, ref_next.position_ned_m(2) - n.position_ned_m(2));
    if (err > band_m) stats.settle_time_s = t + kControlDt;
  }
  stats.final_state = plant.nav_state();
  return stats;
}

// Figure 4-7's case: 10 deg in roll, pitch and yaw and 0.5 m in x, y and z off the hover point.
RunStats recover_from_offset(double psi_d_rad, const ControllerParams& cp = {},
                             const PlantParams& pp = {}, double duration_s = 40.0) {
  CascadedController controller(cp);
  Plant plant(pp);
  const Eigen::Vector3d target(1.0, -2.0, -1.5);
  NavState start;
  start.position_ned_m = target + Eigen::Vector3d(0.5, 0.5, 0.5);
  start.euler_rad = {deg_to_rad(10.0), deg_to_rad(10.0), psi_d_rad + deg_to_rad(10.0)};
  plant.set_state(start);
  const Reference ref = hold_reference(target, psi_d_rad);
  RunStats stats = fly(controller, plant, [&](double) { return ref; }, duration_s, 0.05);
  stats.final_state.position_ned_m -= target;
  stats.final_state.euler_rad(2) = math::wrap_pi(stats.final_state.euler_rad(2) - psi_d_rad);
  return stats;
}

TEST(ClosedLoop, Table41GainsSettleFromHalfMetreOffsetAtSeveralHeadings) {
  for (double psi_deg : {0.0, 90.0, -135.0, 179.0}) {
    const RunStats s = recover_from_offset(deg_to_rad(psi_deg));
    SCOPED_TRACE(psi_deg);
    EXPECT_LT(s.final_state.position_ned_m.norm(), 0.01);
    EXPECT_LT(s.final_state.velocity_ned_m_s.norm(), 0.005);
    EXPECT_LT(s.final_state.euler_rad.cwiseAbs().maxCoeff(), deg_to_rad(0.2));
    EXPECT_LT(s.final_state.rate_body_rad_s.norm(), 0.01);
    EXPECT_LT(s.settle_time_s, 20.0);
    EXPECT_LT(s.max_position_error_m, 1.0);  // no excursion beyond the start offset + margin
    EXPECT_LT(s.max_tilt_rad, deg_to_rad(25.0));
    std::cout << "[figure] hover recovery psi_d " << psi_deg << " deg: settle(5 cm) "
              << s.settle_time_s << " s, max error " << s.max_position_error_m
              << " m, max tilt " << math::rad_to_deg(s.max_tilt_rad) << " deg, final error "
              << s.final_state.position_ned_m.norm() << " m\n";
  }
}

TEST(ClosedLoop, AltitudeIntegratorRemovesMassMismatch) {
  PlantParams heavy;
  heavy.mass_kg = 0.60;  // the controller still assumes 0.53 kg
  const RunStats with_i = recover_from_offset(0.0, {}, heavy, 90.0);
  EXPECT_LT(std::abs(with_i.final_state.position_ned_m(2)), 0.005);
  ControllerParams no_i;
  no_i.z.ki = 0.0;
  const RunStats without_i = recover_from_offset(0.0, no_i, heavy, 90.0);
  // P-only steady error: kp (h - h_d) = -(m_true - m) g  ->  sags by 0.07 * 9.806 / 8 m.
  EXPECT_NEAR(without_i.final_state.position_ned_m(2), 0.07 * 9.806 / 8.0, 1e-3);
  std::cout << "[figure] +13% mass: final z error with Ki " << with_i.final_state.position_ned_m(2)
            << " m, without " << without_i.final_state.position_ned_m(2) << " m\n";
}

TEST(ClosedLoop, TracksInterpolatedWaypoints) {
  // A 1 m square at 1.5 m height at 0.1 m/s with a yaw turn, like figures 4-8 and 4-9.
  const Trajectory traj({{0.0, {0.0, 0.0, -1.5}, 0.0},
                         {10.0, {1.0, 0.0, -1.5}, 0.0},
                         {20.0, {1.0, 1.0, -1.5}, deg_to_rad(90.0)},
                         {30.0, {0.0, 1.0, -1.0}, deg_to_rad(180.0)},
                         {40.0, {0.0, 0.0, -1.5}, deg_to_rad(-90.0)}});
  CascadedController controller;
  Plant plant;
  NavState start;
  start.position_ned_m = {0.0, 0.0, -1.5};
  plant.set_state(start);
  const RunStats s = fly(controller, plant, [&](double t) { return traj.sample(t); }, 60.0, 0.05);
  EXPECT_LT(s.max_position_error_m, 0.25);
  EXPECT_LT((s.final_state.position_ned_m - Eigen::Vector3d(0.0, 0.0, -1.5)).norm(), 0.02);
  EXPECT_NEAR(math::wrap_pi(s.final_state.euler_rad(2) + deg_to_rad(90.0)), 0.0, deg_to_rad(0.5));
  EXPECT_EQ(s.saturated_steps, 0);
  std::cout << "[figure] square at 0.1 m/s: max tracking error " << s.max_position_error_m
            << " m\n";
}

TEST(ClosedLoop, ConditionalIntegrationReducesClimbOvershootWhenThrustSaturates) {
  // A 10 m step climb with the rotors limited to 230 rad/s (max thrust 1.27 m g): r1 sits at
  // its limit for over a second. The integral limit is lifted so that only the conditional
  // integration is under test.
  auto climb = [](bool conditional) {
    ControllerParams cp = testing::table41_without_bands();
    cp.mixer.rotor_speed_max_rad_s = 230.0;
    cp.z.integral_limit = 1e9;
    cp.z.conditional_integration = conditional;
    CascadedController controller(cp);
    Plant plant;
    NavState start;
    start.position_ned_m = {0.0, 0.0, -1.0};
    plant.set_state(start);
    const Reference ref = hold_reference({0.0, 0.0, -11.0}, 0.0);
    return fly(controller, plant, [&](double) { return ref; }, 80.0, 0.05);
  };
  const RunStats with_aw = climb(true);
  const RunStats without_aw = climb(false);
  EXPECT_GT(with_aw.altitude_clipped_steps, 100);
  EXPECT_LT(with_aw.max_climb_overshoot_m, 0.5 * without_aw.max_climb_overshoot_m);
  EXPECT_LT(with_aw.settle_time_s, without_aw.settle_time_s);
  EXPECT_LT(std::abs(with_aw.final_state.position_ned_m(2) + 11.0), 0.01);
  std::cout << "[figure] 10 m climb, Omega_max 230 rad/s (r1 clipped "
            << with_aw.altitude_clipped_steps * kControlDt << " s): overshoot with conditional "
            << "integration " << with_aw.max_climb_overshoot_m << " m, without "
            << without_aw.max_climb_overshoot_m << " m; settle(5 cm) " << with_aw.settle_time_s
            << " s vs " << without_aw.settle_time_s << " s\n";
}

}  // namespace
}  // namespace quadnav::control
