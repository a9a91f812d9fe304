#include "quadnav/control/trajectory.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"

namespace quadnav::control {
namespace {

using math::deg_to_rad;

std::vector<Waypoint> three_waypoints() {
  return {{0.0, {0.0, 0.0, -1.0}, 0.0},
          {2.0, {2.0, 4.0, -1.0}, 0.5},
          {5.0, {2.0, 4.0, -2.5}, -0.4}};
}

void expect_vec_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  EXPECT_LT((a - b).norm(), tol) << "a = " << a.transpose() << ", b = " << b.transpose();
}

TEST(Trajectory, InterpolatedAtAndBetweenWaypoints) {
  const Trajectory traj(three_waypoints());
  // At the first waypoint: its position and the first segment's slope.
  Reference r = traj.sample(0.0);
  expect_vec_near(r.position_ned_m, {0.0, 0.0, -1.0}, 1e-12);
  expect_vec_near(r.velocity_ned_m_s, {1.0, 2.0, 0.0}, 1e-12);
  EXPECT_NEAR(r.psi_rate_rad_s, 0.25, 1e-12);
  // Half-way along segment 0.
  r = traj.sample(1.0);
  expect_vec_near(r.position_ned_m, {1.0, 2.0, -1.0}, 1e-12);
  expect_vec_near(r.velocity_ned_m_s, {1.0, 2.0, 0.0}, 1e-12);
  EXPECT_NEAR(r.psi_rad, 0.25, 1e-12);
  // At the middle waypoint the next segment starts (right-continuous velocity).
  r = traj.sample(2.0);
  expect_vec_near(r.position_ned_m, {2.0, 4.0, -1.0}, 1e-12);
  expect_vec_near(r.velocity_ned_m_s, {0.0, 0.0, -0.5}, 1e-12);
  EXPECT_NEAR(r.psi_rad, 0.5, 1e-12);
  EXPECT_NEAR(r.psi_rate_rad_s, -0.3, 1e-12);
  // Just before it: segment 0 still, position continuous.
  r = traj.sample(2.0 - 1e-9);
  expect_vec_near(r.position_ned_m, {2.0, 4.0, -1.0}, 1e-8);
  expect_vec_near(r.velocity_ned_m_s, {1.0, 2.0, 0.0}, 1e-12);
  // One third into segment 1.
  r = traj.sample(3.0);
  expect_vec_near(r.position_ned_m, {2.0, 4.0, -1.5}, 1e-12);
  EXPECT_NEAR(r.psi_rad, 0.5 - 0.3, 1e-12);
}

TEST(Trajectory, HoldsBeforeFirstAndAfterLast) {
  std::vector<Waypoint> wps = three_waypoints();
  for (auto& w : wps) w.t_s += 10.0;
  const Trajectory traj(wps);
  for (double t : {-100.0, 0.0, 9.999}) {
    const Reference r = traj.sample(t);
    expect_vec_near(r.position_ned_m, wps.front().position_ned_m, 0.0 + 1e-15);
    EXPECT_EQ(r.velocity_ned_m_s.norm(), 0.0);
    EXPECT_EQ(r.psi_rate_rad_s, 0.0);
  }
  for (double t : {15.0, 15.001, 1e6, std::numeric_limits<double>::infinity()}) {
    const Reference r = traj.sample(t);
    expect_vec_near(r.position_ned_m, wps.back().position_ned_m, 1e-15);
    EXPECT_EQ(r.velocity_ned_m_s.norm(), 0.0);
    EXPECT_DOUBLE_EQ(r.psi_rad, -0.4);
  }
  const Trajectory single({{3.0, {1.0, 2.0, 3.0}, 4.0}});
  EXPECT_NEAR(single.sample(0.0).psi_rad, math::wrap_pi(4.0), 1e-15);
  expect_vec_near(single.sample(7.0).position_ned_m, {1.0, 2.0, 3.0}, 1e-15);
}

TEST(Trajectory, InterpolatedVelocityIsTheDerivativeOfPosition) {
  const Trajectory traj(three_waypoints());
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> t_dist(0.01, 4.99);
  for (int k = 0; k < 200; ++k) {
    const double t = t_dist(rng);
    if (std::abs(t - 2.0) < 1e-3) continue;
    const double h = 1e-5;
    const Eigen::Vector3d numeric =
        (traj.sample(t + h).position_ned_m - traj.sample(t - h).position_ned_m) / (2.0 * h);
    expect_vec_near(traj.sample(t).velocity_ned_m_s, numeric, 1e-7);
  }
}

TEST(Trajectory, YawTakesTheShortWayAcrossPlusMinusPi) {
  const Trajectory traj({{0.0, {0.0, 0.0, 0.0}, deg_to_rad(170.0)},
                         {2.0, {0.0, 0.0, 0.0}, deg_to_rad(-170.0)},
                         {4.0, {0.0, 0.0, 0.0}, deg_to_rad(-150.0)}});
  // +20 deg over 2 s through 180 deg, not -340 deg.
  EXPECT_NEAR(traj.sample(0.0).psi_rate_rad_s, deg_to_rad(10.0), 1e-12);
  EXPECT_NEAR(traj.sample(0.5).psi_rad, deg_to_rad(175.0), 1e-12);
  EXPECT_NEAR(traj.sample(1.0).psi_rad, -std::numbers::pi, 1e-12);  // [-pi, pi)
  EXPECT_NEAR(traj.sample(1.5).psi_rad, deg_to_rad(-175.0), 1e-12);
  EXPECT_NEAR(traj.sample(3.0).psi_rad, deg_to_rad(-160.0), 1e-12);
  // The other way: -170 to 170 goes down through -180.
  const Trajectory back({{0.0, {0.0, 0.0, 0.0}, deg_to_rad(-170.0)},
                         {1.0, {0.0, 0.0, 0.0}, deg_to_rad(170.0)}});
  EXPECT_NEAR(back.sample(0.0).psi_rate_rad_s, deg_to_rad(-20.0), 1e-12);
  EXPECT_NEAR(back.sample(0.75).psi_rad, deg_to_rad(175.0), 1e-12);
  // Waypoint yaw given outside [-pi, pi) is the same heading.
  const Trajectory unwrapped({{0.0, {0.0, 0.0, 0.0}, deg_to_rad(350.0)},
                              {1.0, {0.0, 0.0, 0.0}, deg_to_rad(10.0)}});
  EXPECT_NEAR(unwrapped.sample(0.0).psi_rate_rad_s, deg_to_rad(20.0), 1e-12);
  EXPECT_NEAR(unwrapped.sample(0.5).psi_rad, 0.0, 1e-12);
  for (double t = 0.0; t < 4.0; t += 0.01) {
    const double psi = traj.sample(t).psi_rad;
    EXPECT_GE(psi, -std::numbers::pi);
    EXPECT_LT(psi, std::numbers::pi);
  }
}

TEST(Trajectory, DiscreteJumpsAtWaypointTimes) {
  const std::vector<Waypoint> wps = three_waypoints();
  const Trajectory traj(wps, TrajectoryMode::kDiscrete);
  expect_vec_near(traj.sample(-1.0).position_ned_m, wps[0].position_ned_m, 1e-15);
  expect_vec_near(traj.sample(1.999).position_ned_m, wps[0].position_ned_m, 1e-15);
  expect_vec_near(traj.sample(2.0).position_ned_m, wps[1].position_ned_m, 1e-15);
  expect_vec_near(traj.sample(4.999).position_ned_m, wps[1].position_ned_m, 1e-15);
  expect_vec_near(traj.sample(5.0).position_ned_m, wps[2].position_ned_m, 1e-15);
  EXPECT_DOUBLE_EQ(traj.sample(3.0).psi_rad, 0.5);
  for (double t : {0.0, 1.0, 2.0, 3.0, 6.0}) {
    EXPECT_EQ(traj.sample(t).velocity_ned_m_s.norm(), 0.0);
    EXPECT_EQ(traj.sample(t).psi_rate_rad_s, 0.0);
  }
}

TEST(Trajectory, MinimumJerkIsSmoothAndStopsAtWaypoints) {
  const std::vector<Waypoint> wps = three_waypoints();
  const Trajectory traj(wps, TrajectoryMode::kMinimumJerk);
  for (const Waypoint& w : wps) {
    const Reference r = traj.sample(w.t_s);
    expect_vec_near(r.position_ned_m, w.position_ned_m, 1e-12);
    EXPECT_LT(r.velocity_ned_m_s.norm(), 1e-12);
    EXPECT_LT(r.acceleration_ned_m_s2.norm(), 1e-12);
  }
  // Half-way by symmetry; peak speed 15/8 of the mean.
  const Reference mid = traj.sample(1.0);
  expect_vec_near(mid.position_ned_m, {1.0, 2.0, -1.0}, 1e-12);
  expect_vec_near(mid.velocity_ned_m_s, 1.875 * Eigen::Vector3d(1.0, 2.0, 0.0), 1e-12);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> t_dist(0.01, 4.99);
  for (int k = 0; k < 200; ++k) {
    const double t = t_dist(rng);
    const double h = 1e-5;
    const Reference a = traj.sample(t - h), b = traj.sample(t + h), r = traj.sample(t);
    expect_vec_near(r.velocity_ned_m_s, (b.position_ned_m - a.position_ned_m) / (2.0 * h), 1e-6);
    expect_vec_near(r.acceleration_ned_m_s2,
                    (b.velocity_ned_m_s - a.velocity_ned_m_s) / (2.0 * h), 1e-5);
    EXPECT_NEAR(r.psi_rate_rad_s, math::wrap_pi(b.psi_rad - a.psi_rad) / (2.0 * h), 1e-6);
  }
}

TEST(Trajectory, RejectsInvalidWaypoints) {
  EXPECT_THROW(Trajectory({}), std::invalid_argument);
  EXPECT_THROW(Trajectory({{0.0, {0, 0, 0}, 0.0}, {0.0, {1, 0, 0}, 0.0}}), std::invalid_argument);
  EXPECT_THROW(Trajectory({{1.0, {0, 0, 0}, 0.0}, {0.5, {1, 0, 0}, 0.0}}), std::invalid_argument);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Trajectory({{nan, {0, 0, 0}, 0.0}}), std::invalid_argument);
  EXPECT_THROW(Trajectory({{inf, {0, 0, 0}, 0.0}}), std::invalid_argument);
  EXPECT_THROW(Trajectory({{0.0, {0, nan, 0}, 0.0}}), std::invalid_argument);
  EXPECT_THROW(Trajectory({{0.0, {0, 0, 0}, inf}}), std::invalid_argument);
  try {
    Trajectory({{0.0, {0, 0, 0}, 0.0}, {1.0, {0, 0, 0}, 0.0}, {1.0, {0, 0, 0}, 0.0}});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("waypoint 2"), std::string::npos) << e.what();
  }
  const Trajectory ok({{0.0, {0, 0, 0}, 0.0}});
  EXPECT_THROW((void)ok.sample(nan), std::invalid_argument);
}

}  // namespace
}  // namespace quadnav::control
