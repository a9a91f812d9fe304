#include "quadnav/control/controller.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <new>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "test_plant.hpp"

// Count heap allocations, to show that update() makes none.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The replacement pair is malloc/free; GCC cannot see that operator new is replaced too.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace quadnav::control {
namespace {

using math::deg_to_rad;

constexpr double kDt = 0.01;  // App. A-1 sampling period
constexpr double kWeight = 0.53 * 9.806;

NavState at(const Eigen::Vector3d& pos, double phi = 0.0, double theta = 0.0, double psi = 0.0) {
  NavState s;
  s.position_ned_m = pos;
  s.euler_rad = {phi, theta, psi};
  return s;
}

ControllerOutput one_step(const NavState& s, const Reference& ref) {
  CascadedController c(testing::table41_without_bands());
  return c.update(s, ref, kDt);
}

TEST(ControllerSigns, HoverAtTargetGivesWeightAndNoTilt) {
  const Reference ref = hold_reference({1.0, 2.0, -1.5}, 0.3);
  const ControllerOutput out = one_step(at({1.0, 2.0, -1.5}, 0.0, 0.0, 0.3), ref);
  EXPECT_NEAR(out.U(kU1), kWeight, 1e-12);  // (4-10) with r1 = 0
  EXPECT_NEAR(out.U.tail<3>().norm(), 0.0, 1e-15);
  EXPECT_EQ(out.phi_d, 0.0);
  EXPECT_EQ(out.theta_d, 0.0);
  EXPECT_NEAR(out.U_achieved(kU1), kWeight, 1e-9);
}

TEST(ControllerSigns, NorthOfTargetPitchesUpAtZeroYaw) {
  // x > x_d: must accelerate -x, i.e. theta_d > 0 (thrust tilts backwards).
  const ControllerOutput out = one_step(at({0.5, 0.0, -1.0}), hold_reference({0, 0, -1.0}, 0.0));
  EXPECT_GT(out.u_x, 0.0);
  EXPECT_GT(out.theta_d, 0.0);
  EXPECT_NEAR(out.phi_d, 0.0, 1e-15);
  EXPECT_NEAR(out.theta_d, 0.09 * 0.5, 1e-12);  // Table 4-1 x gain -0.09 on e = +0.5
}

TEST(ControllerSigns, EastOfTargetRollsLeftAtZeroYaw) {
  // y > y_d: must accelerate -y (west), i.e. phi_d < 0.
  const ControllerOutput out = one_step(at({0.0, 0.5, -1.0}), hold_reference({0, 0, -1.0}, 0.0));
  EXPECT_LT(out.phi_d, 0.0);
  EXPECT_NEAR(out.theta_d, 0.0, 1e-15);
  EXPECT_NEAR(out.phi_d, -0.09 * 0.5, 1e-12);
}

TEST(ControllerSigns, HeadingEastTargetNorthRollsLeft) {
  // psi = 90 deg: nose east, north is the vehicle's left: phi_d < 0, no pitch.
  const ControllerOutput out =
      one_step(at({-0.5, 0.0, -1.0}, 0.0, 0.0, deg_to_rad(90.0)),
               hold_reference({0, 0, -1.0}, deg_to_rad(90.0)));
  EXPECT_LT(out.phi_d, 0.0);
  EXPECT_NEAR(out.theta_d, 0.0, 1e-12);
  // Target east = straight ahead: nose down, theta_d < 0.
  const ControllerOutput ahead =
      one_step(at({0.0, -0.5, -1.0}, 0.0, 0.0, deg_to_rad(90.0)),
               hold_reference({0, 0, -1.0}, deg_to_rad(90.0)));
  EXPECT_LT(ahead.theta_d, 0.0);
  EXPECT_NEAR(ahead.phi_d, 0.0, 1e-12);
}

// Horizontal NED acceleration from hover thrust at attitude (phi, theta, psi), (3-5) column 3.
Eigen::Vector2d horizontal_accel(double phi, double theta, double psi) {
  const Eigen::Vector3d a = -9.806 * math::dcm_from_euler(phi, theta, psi).col(2);
  return a.head<2>();
}

TEST(ControllerSigns, TiltCommandAcceleratesTowardsTargetAtAnyHeading) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> offset(-0.5, 0.5);
  int thesis_wrong = 0;
  for (int k = 0; k < 500; ++k) {
    const double psi = angle(rng);
    const Eigen::Vector3d pos(offset(rng), offset(rng), -1.0);
    const ControllerOutput out =
        one_step(at(pos, 0.0, 0.0, psi), hold_reference({0, 0, -1.0}, psi));
    const Eigen::Vector2d to_target = -pos.head<2>();
    const Eigen::Vector2d a = horizontal_accel(out.phi_d, out.theta_d, psi);
    // Small angles: the acceleration points at the target within a fraction of a degree.
    EXPECT_GT(a.normalized().dot(to_target.normalized()), std::cos(deg_to_rad(1.0)))
        << "psi " << psi;
    // The thesis's printed (4-7), (4-8) with the same U_x, U_y.
    const double phi_t = -std::sin(psi) * out.u_x + std::cos(psi) * out.u_y;
    const double theta_t = std::cos(psi) * out.u_x + std::sin(psi) * out.u_y;
    if (horizontal_accel(phi_t, theta_t, psi).dot(to_target) < 0.0) ++thesis_wrong;
  }
  // The printed form points away from the target for a large share of headings.
  EXPECT_GT(thesis_wrong, 100);
}

TEST(ControllerSigns, BelowTargetIncreasesThrustAboveReducesIt) {
  const Reference ref = hold_reference({0, 0, -1.0}, 0.0);
  const ControllerOutput below = one_step(at({0, 0, -0.5}), ref);  // z > z_d: too low
  EXPECT_GT(below.r1_N, 0.0);
  EXPECT_GT(below.U(kU1), kWeight);
  EXPECT_NEAR(below.r1_N, 8.0 * 0.5 + 0.5 * 0.5 * kDt, 1e-12);  // Table 4-1 z gains
  const ControllerOutput above = one_step(at({0, 0, -1.5}), ref);
  EXPECT_LT(above.U(kU1), kWeight);
  // Sinking (w > 0) at the target also asks for more thrust (D term).
  NavState sinking = at({0, 0, -1.0});
  sinking.velocity_ned_m_s = {0, 0, 0.2};
  EXPECT_GT(one_step(sinking, ref).U(kU1), kWeight);
}

TEST(ControllerSigns, AttitudeErrorsGiveCorrectingMoments) {
  const Reference ref = hold_reference({0, 0, -1.0}, 0.0);
  // Rolled right (phi > phi_d = 0): U2 < 0, rotor 2 (right) faster than rotor 4 (left).
  ControllerOutput out = one_step(at({0, 0, -1.0}, 0.1), ref);
  EXPECT_LT(out.U(kU2), 0.0);
  EXPECT_GT(out.rotor_speed_cmd_rad_s(1), out.rotor_speed_cmd_rad_s(3));
  EXPECT_NEAR(out.U(kU2), -0.9 * 0.1 - 0.3 * 0.1 * kDt, 1e-12);
  // Rolling right (p > 0) at zero error: damping, U2 < 0.
  NavState rolling = at({0, 0, -1.0});
  rolling.rate_body_rad_s = {0.5, 0, 0};
  EXPECT_LT(one_step(rolling, ref).U(kU2), 0.0);
  // Nose up: U3 < 0, rear rotor 3 faster than front rotor 1.
  out = one_step(at({0, 0, -1.0}, 0.0, 0.1), ref);
  EXPECT_LT(out.U(kU3), 0.0);
  EXPECT_GT(out.rotor_speed_cmd_rad_s(2), out.rotor_speed_cmd_rad_s(0));
  // Yawed right of the target: U4 < 0.
  out = one_step(at({0, 0, -1.0}, 0.0, 0.0, 0.2), ref);
  EXPECT_LT(out.U(kU4), 0.0);
  // Yaw error across +-pi: psi = 179 deg, psi_d = -179 deg is 2 deg short of the target
  // going positive, so U4 > 0 (not the 358 deg the other way).
  out = one_step(at({0, 0, -1.0}, 0.0, 0.0, deg_to_rad(179.0)),
                 hold_reference({0, 0, -1.0}, deg_to_rad(-179.0)));
  EXPECT_GT(out.U(kU4), 0.0);
  EXPECT_NEAR(out.U(kU4), 0.06 * deg_to_rad(2.0) + 0.01 * deg_to_rad(2.0) * kDt, 1e-12);
  // Yaw-rate reference: lagging a positive psi rate asks for positive U4.
  Reference turning = hold_reference({0, 0, -1.0}, 0.0);
  turning.psi_rate_rad_s = 0.5;
  EXPECT_GT(one_step(at({0, 0, -1.0}), turning).U(kU4), 0.0);
}

TEST(ControllerSigns, EulerRateErrorUsesEulerRatesNotBodyRates) {
  // At phi = 60 deg, theta = 0 a body rate r is partly a pitch rate: theta_dot = -sin(phi) r.
  NavState s = at({0, 0, -1.0}, deg_to_rad(60.0), 0.0, 0.0);
  s.rate_body_rad_s = {0, 0, 1.0};
  ControllerParams p;
  p.roll = p.pitch = PidParams{.kd = 1.0};  // D only
  p.yaw = PidParams{.kd = 1.0};
  CascadedController c(p);
  const ControllerOutput out = c.update(s, hold_reference({0, 0, -1.0}, 0.0), kDt);
  EXPECT_NEAR(out.U(kU3), std::sin(deg_to_rad(60.0)), 1e-12);  // -kd * theta_dot
  EXPECT_NEAR(out.U(kU4), -std::cos(deg_to_rad(60.0)), 1e-12);  // -kd * psi_dot
}

TEST(Controller, TiltCommandLimited) {
  const ControllerOutput out =
      one_step(at({30.0, -40.0, -1.0}), hold_reference({0, 0, -1.0}, 0.0));
  EXPECT_NEAR(std::hypot(out.phi_d, out.theta_d), deg_to_rad(20.0), 1e-12);
  // Direction kept: both axes at their 20 deg per-axis limit, so 45 deg in (phi, theta);
  // north of the target pitches up, west of it rolls right.
  EXPECT_NEAR(out.theta_d, out.phi_d, 1e-12);
  EXPECT_GT(out.theta_d, 0.0);
}

TEST(Controller, ThrustCompensatesTiltWithFloor) {
  const Reference ref = hold_reference({0, 0, -1.0}, 0.0);
  ControllerOutput out = one_step(at({0, 0, -1.0}, deg_to_rad(20.0), deg_to_rad(10.0)), ref);
  EXPECT_NEAR(out.U(kU1), kWeight / (std::cos(deg_to_rad(20.0)) * std::cos(deg_to_rad(10.0))),
              1e-12);  // (4-10)
  out = one_step(at({0, 0, -1.0}, deg_to_rad(80.0)), ref);
  EXPECT_NEAR(out.U(kU1), kWeight / 0.5, 1e-12);  // floored, not / cos 80 deg
  out = one_step(at({0, 0, -1.0}, deg_to_rad(170.0)), ref);  // inverted
  EXPECT_NEAR(out.U(kU1), kWeight / 0.5, 1e-12);
}

TEST(Controller, MixerSaturationHoldsAltitudeIntegrator) {
  // 20 m below the target with rotors limited: r1 is clipped, the z integrator must not wind.
  CascadedController c(testing::table41_without_bands());
  const Reference ref = hold_reference({0, 0, -21.0}, 0.0);
  for (int k = 0; k < 500; ++k) c.update(at({0, 0, -1.0}), ref, kDt);
  EXPECT_EQ(c.pid(Loop::kZ).integral(), 0.0);
  EXPECT_TRUE(c.pid(Loop::kZ).output_clipped());
  // The rotor limit itself, through the mixer feedback: a yaw demand far beyond what the rotors give.
  ControllerParams p = testing::table41_without_bands();
  p.yaw.kp = 10.0;
  CascadedController y(p);
  for (int k = 0; k < 50; ++k) y.update(at({0, 0, -1.0}, 0.0, 0.0, 1.0), ref, kDt);
  const ControllerOutput out = y.update(at({0, 0, -1.0}, 0.0, 0.0, 1.0), ref, kDt);
  ASSERT_EQ(out.input_saturation[kU4], Saturation::kLower);
  // Only the first step (before any feedback) integrated.
  EXPECT_NEAR(y.pid(Loop::kYaw).integral(), 1.0 * kDt, 1e-15);
}

TEST(Controller, ResetRestoresFreshBehaviour) {
  CascadedController a(testing::table41_without_bands()), b(testing::table41_without_bands());
  const Reference ref = hold_reference({0, 0, -1.0}, 0.5);
  NavState s = at({0.3, -0.2, -0.8}, 0.05, -0.04, 0.1);
  for (int k = 0; k < 200; ++k) a.update(s, ref, kDt);
  EXPECT_NE(a.pid(Loop::kZ).integral(), 0.0);
  a.reset();
  for (Loop l : {Loop::kX, Loop::kY, Loop::kZ, Loop::kRoll, Loop::kPitch, Loop::kYaw}) {
    EXPECT_EQ(a.pid(l).integral(), 0.0);
  }
  for (int k = 0; k < 20; ++k) {
    s.position_ned_m(0) += 0.01;
    const ControllerOutput oa = a.update(s, ref, kDt);
    const ControllerOutput ob = b.update(s, ref, kDt);
    EXPECT_EQ(oa.rotor_speed_cmd_rad_s, ob.rotor_speed_cmd_rad_s);  // bit for bit
    EXPECT_EQ(oa.U, ob.U);
  }
}

TEST(Controller, UpdateDoesNotAllocate) {
  CascadedController c;
  CascadedController e(with_loops({}, EstimateLoops{}));  // with the velocity observer and feed-forwards
  const Trajectory traj({{0.0, {0, 0, -1}, 0.0}, {5.0, {1, 1, -1}, 1.0}}, TrajectoryMode::kMinimumJerk);
  NavState s = at({0.1, 0.2, -0.9}, 0.01, 0.02, 0.03);
  const long before = g_allocations.load();
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const Reference ref = traj.sample(k * kDt);
    sink += c.update(s, ref, kDt).rotor_speed_cmd_rad_s.sum();
    sink += e.update(s, ref, kDt).rotor_speed_cmd_rad_s.sum();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(Controller, RejectsBadParametersAndInputs) {
  ControllerParams p;
  p.mass_kg = 0.0;
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);
  p = {};
  p.tilt_limit_rad = deg_to_rad(95.0);
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);
  p = {};
  p.min_cos_tilt = 0.0;
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);
  p = {};
  p.mixer.rotor_speed_max_rad_s = 150.0;  // 4 b 150^2 = 2.8 N < m g
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);
  p = {};
  p.z.output_min = 1.0;
  p.z.output_max = -1.0;
  EXPECT_THROW(CascadedController{p}, std::invalid_argument);

  CascadedController c;
  const Reference ref = hold_reference({0, 0, -1}, 0.0);
  EXPECT_THROW(c.update(at({0, 0, -1}), ref, 0.0), std::invalid_argument);
  NavState bad = at({0, 0, -1});
  bad.rate_body_rad_s(1) = std::nan("");
  EXPECT_THROW(c.update(bad, ref, kDt), std::invalid_argument);
  Reference bad_ref = ref;
  bad_ref.psi_rad = std::numeric_limits<double>::infinity();
  EXPECT_THROW(c.update(at({0, 0, -1}), bad_ref, kDt), std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::control
