// Room geometry and ray casting (math/room.hpp): (5-9), (5-10), the exact first hit, and
// derivatives through the templated code.

#include "quadnav/math/room.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <unsupported/Eigen/AutoDiff>

#include "quadnav/math/rotation.hpp"

namespace {

using quadnav::math::contains;
using quadnav::math::dcm_from_euler;
using quadnav::math::deg_to_rad;
using quadnav::math::first_hit;
using quadnav::math::IrSensor;
using quadnav::math::kIrSensorCount;
using quadnav::math::ray_distance_to_wall;
using quadnav::math::Room;
using quadnav::math::Wall;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr IrSensor kAllSensors[] = {IrSensor::kX1, IrSensor::kX2, IrSensor::kY1,
                                    IrSensor::kY2, IrSensor::kZ1, IrSensor::kZ2};
// The wall each sensor sees at level attitude (5-9).
constexpr Wall kLevelWall[] = {Wall::kXFar, Wall::kXNear, Wall::kYFar,
                               Wall::kYNear, Wall::kFloor, Wall::kCeiling};

// (5-9): level and aligned, from the CoG.
double level_range(const Room& r, IrSensor s, const Vector3d& p) {
  switch (s) {
    case IrSensor::kX1: return r.x_room_m - p.x();
    case IrSensor::kX2: return p.x();
    case IrSensor::kY1: return r.y_room_m - p.y();
    case IrSensor::kY2: return p.y();
    case IrSensor::kZ1: return -p.z();
    case IrSensor::kZ2: return r.z_room_m + p.z();
  }
  return 0.0;
}

Vector3d random_inside(const Room& r, std::mt19937_64& gen, double margin) {
  std::uniform_real_distribution<double> u(0.0, 1.0);  // test-only draws; values never compared across platforms
  return Vector3d(margin + (r.x_room_m - 2 * margin) * u(gen),
                  margin + (r.y_room_m - 2 * margin) * u(gen),
                  -r.z_room_m + margin + (r.z_room_m - 2 * margin) * u(gen));
}

TEST(Room, ContainsIsTheClosedBox) {
  const Room room{4.05, 3.82, 2.56, 0.0};
  EXPECT_TRUE(contains(room, Vector3d(1.0, 1.0, -1.0)));
  EXPECT_TRUE(contains(room, Vector3d(0.0, 3.82, 0.0)));      // on the boundary
  EXPECT_TRUE(contains(room, Vector3d(4.05, 0.0, -2.56)));
  EXPECT_FALSE(contains(room, Vector3d(-1e-9, 1.0, -1.0)));
  EXPECT_FALSE(contains(room, Vector3d(1.0, 3.82 + 1e-9, -1.0)));
  EXPECT_FALSE(contains(room, Vector3d(1.0, 1.0, 1e-9)));     // below the floor (z down)
  EXPECT_FALSE(contains(room, Vector3d(1.0, 1.0, -2.57)));    // above the ceiling
}

TEST(Room, RayDistanceSignsAndParallelRays) {
  const Room room{};
  const Vector3d p(1.0, 3.0, -0.5);
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kXFar, p, Vector3d(1, 0, 0)), 3.0);
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kXNear, p, Vector3d(1, 0, 0)), -1.0);  // away
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kYNear, p, Vector3d(0, -1, 0)), 3.0);
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kFloor, p, Vector3d(0, 0, 1)), 0.5);
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kCeiling, p, Vector3d(0, 0, -1)), 3.5);
  EXPECT_DOUBLE_EQ(ray_distance_to_wall(room, Wall::kCeiling, p, Vector3d(0, 0, 1)), -3.5);  // away
  EXPECT_EQ(ray_distance_to_wall(room, Wall::kFloor, p, Vector3d(1, 0, 0)),
            std::numeric_limits<double>::infinity());
}

TEST(Room, LevelAttitudeGivesEquation5_9) {
  const Room room{4.05, 3.82, 2.56, deg_to_rad(87.0)};
  std::mt19937_64 gen(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3d p = random_inside(room, gen, 0.01);
    const Matrix3d R = dcm_from_euler(0.0, 0.0, 0.0);
    for (int i = 0; i < kIrSensorCount; ++i) {
      const IrSensor s = kAllSensors[i];
      const auto hit = first_hit(room, p, Vector3d(R * quadnav::math::ir_axis_body(s)));
      EXPECT_EQ(hit.wall, kLevelWall[i]);
      EXPECT_NEAR(hit.distance_m, level_range(room, s, p), 1e-12);
      // With the mounting offset the ray starts r_s further out along its own axis.
      const Vector3d r = quadnav::math::ir_default_offset_body_m(s);
      EXPECT_NEAR(quadnav::math::ir_range_to_wall(room, kLevelWall[i], s, p, R, r),
                  level_range(room, s, p) - r.norm(), 1e-12);
    }
  }
}

TEST(Room, SmallAnglesMatchEquation5_10) {
  const Room room{};
  std::mt19937_64 gen(2);
  std::uniform_real_distribution<double> angle(-0.1, 0.1);
  double max_y_rel_err = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const Vector3d p = random_inside(room, gen, 1.0);
    const double phi = angle(gen), theta = angle(gen), psi = angle(gen);
    const Matrix3d R = dcm_from_euler(phi, theta, psi);
    for (int i = 0; i < kIrSensorCount; ++i) {
      const IrSensor s = kAllSensors[i];
      const auto hit = first_hit(room, p, Vector3d(R * quadnav::math::ir_axis_body(s)));
      ASSERT_EQ(hit.wall, kLevelWall[i]);  // small angles: each sensor still sees its own wall
      const double thesis = quadnav::math::ir_range_small_angle(room, s, p, phi, theta, psi);
      const double rel = std::abs(hit.distance_m - thesis) / thesis;
      if (s == IrSensor::kY1 || s == IrSensor::kY2) {
        // (5-10) drops sin(phi) sin(theta) sin(psi) from the Y denominator: a third-order error.
        const double bound = 1.5 * std::abs(std::sin(phi) * std::sin(theta) * std::sin(psi)) + 1e-14;
        EXPECT_LE(rel, bound);
        const double exact_denominator =
            std::cos(phi) * std::cos(psi) + std::sin(phi) * std::sin(theta) * std::sin(psi);
        EXPECT_NEAR(hit.distance_m, level_range(room, s, p) / exact_denominator, 1e-12);
        max_y_rel_err = std::max(max_y_rel_err, rel);
      } else {
        EXPECT_LT(rel, 1e-12);  // (5-10) is exact for X and Z
      }
    }
  }
  EXPECT_GT(max_y_rel_err, 1e-5);  // and really is approximate for Y
}

TEST(Room, LargeYawMakesX1SeeTheYWall) {
  const Room room{};
  const Vector3d p(2.0, 3.0, -1.0);
  const double psi = deg_to_rad(60.0);
  const Matrix3d R = dcm_from_euler(0.0, 0.0, psi);
  const Vector3d dir = R * quadnav::math::ir_axis_body(IrSensor::kX1);
  const auto hit = first_hit(room, p, dir);
  EXPECT_EQ(hit.wall, Wall::kYFar);
  EXPECT_NEAR(hit.distance_m, (4.0 - 3.0) / std::sin(psi), 1e-12);  // 1.1547 m
  // The small-angle model would claim the x wall, (4 - 2)/cos(60 deg) = 4 m.
  EXPECT_NEAR(quadnav::math::ir_range_small_angle(room, IrSensor::kX1, p, 0.0, 0.0, psi), 4.0, 1e-12);
  // With the App. C offset the ray starts 0.04 m further along the same line.
  const Vector3d r = quadnav::math::ir_default_offset_body_m(IrSensor::kX1);
  EXPECT_NEAR(quadnav::math::ir_range_to_wall(room, Wall::kYFar, IrSensor::kX1, p, R, r),
              (4.0 - 3.0) / std::sin(psi) - 0.04, 1e-12);
}

TEST(Room, FirstHitIsOnTheBoxAndNearest) {
  const Room room{4.05, 3.82, 2.56, 0.0};
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> n(-1.0, 1.0);  // test-only
  const Vector3d dims(room.x_room_m, room.y_room_m, room.z_room_m);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vector3d p = random_inside(room, gen, 0.0);
    Vector3d dir(n(gen), n(gen), n(gen));
    if (dir.norm() < 1e-3) continue;
    dir.normalize();
    const auto hit = first_hit(room, p, dir);
    ASSERT_GE(hit.distance_m, 0.0);
    const Vector3d q = p + hit.distance_m * dir;
    const int axis = quadnav::math::wall_axis(hit.wall);
    EXPECT_NEAR(q(axis), quadnav::math::wall_coordinate(room, hit.wall), 1e-9);
    Vector3d box_q = q;
    box_q.z() += room.z_room_m;  // z in [0, z_room] after the shift
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(box_q(k), -1e-9);
      EXPECT_LE(box_q(k), dims(k) + 1e-9);
    }
    // No wall is met earlier (any positive distance is at least the first hit's).
    for (int w = 0; w < quadnav::math::kWallCount; ++w) {
      const double t = ray_distance_to_wall(room, static_cast<Wall>(w), p, dir);
      if (t > 0.0) {
        EXPECT_GE(t, hit.distance_m - 1e-12);
      }
    }
  }
}

// The filter differentiates through the templated geometry: derivatives by forward-mode
// autodiff must match central differences of the double version.
TEST(Room, AutodiffThroughRangeMatchesFiniteDifferences) {
  using Derivs = Eigen::Matrix<double, 6, 1>;
  using AD = Eigen::AutoDiffScalar<Derivs>;
  const Room room{4.05, 3.82, 2.56, 0.3};
  std::mt19937_64 gen(4);
  std::uniform_real_distribution<double> angle(-0.5, 0.5);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Matrix<double, 6, 1> x;  // x y z phi theta psi
    x.head<3>() = random_inside(room, gen, 0.5);
    x.tail<3>() = Vector3d(angle(gen), angle(gen), 3.0 * angle(gen));
    for (int i = 0; i < kIrSensorCount; ++i) {
      const IrSensor s = kAllSensors[i];
      const Vector3d r = quadnav::math::ir_default_offset_body_m(s);
      auto range = [&](const auto& v) {
        using T = std::decay_t<decltype(v(0))>;
        const quadnav::math::Mat3<T> R = dcm_from_euler(v(3), v(4), v(5));
        const quadnav::math::Vec3<T> p(v(0), v(1), v(2));
        return quadnav::math::ir_range_to_wall(room, kLevelWall[i], s, p, R, r);
      };
      Eigen::Matrix<AD, 6, 1> xa;
      for (int k = 0; k < 6; ++k) xa(k) = AD(x(k), 6, k);
      const AD value = range(xa);
      EXPECT_NEAR(value.value(), range(x), 1e-12);
      for (int k = 0; k < 6; ++k) {
        const double h = 1e-6;
        Eigen::Matrix<double, 6, 1> xp = x, xm = x;
        xp(k) += h;
        xm(k) -= h;
        const double fd = (range(xp) - range(xm)) / (2 * h);
        const double ad = value.derivatives()(k);
        EXPECT_NEAR(ad, fd, 1e-6 * std::max(1.0, std::abs(fd))) << "sensor " << i << " d/dx" << k;
      }
    }
  }
}

TEST(Room, MagneticReferenceIsPhysicalAndMapsToThesis5_7) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> a(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double inc = a(gen) / 2.0, dec = a(gen), psi_room = a(gen);
    const Room room{4.0, 4.0, 4.0, psi_room};
    const Vector3d m = quadnav::math::magnetic_reference_ned(room, inc, dec);
    EXPECT_NEAR(m.norm(), 1.0, 1e-14);
    EXPECT_NEAR(m.z(), std::sin(inc), 1e-14);  // positive inclination points down (+z)
    // The thesis: body = R(phi, theta, psi + psi_room)^T M0, M0 = [-cos i cos d, -cos i sin d, sin i]
    // (5-6), (5-7). Ours equals it with M0's horizontal components negated.
    const Vector3d M0(-std::cos(inc) * std::cos(dec), -std::cos(inc) * std::sin(dec), std::sin(inc));
    const double phi = a(gen) / 2, theta = a(gen) / 2, psi = a(gen);
    const Vector3d ours = dcm_from_euler(phi, theta, psi).transpose() * m;
    const Vector3d thesis_flipped =
        dcm_from_euler(phi, theta, psi + psi_room).transpose() * Vector3d(-M0.x(), -M0.y(), M0.z());
    EXPECT_LT((ours - thesis_flipped).norm(), 1e-12);
  }
  // Facing magnetic north (psi + psi_room - d = 0), level: the field lies in the x-z plane, x > 0.
  const Room room{4.0, 4.0, 4.0, deg_to_rad(87.0)};
  const double inc = deg_to_rad(60.0), dec = deg_to_rad(2.0);
  const Vector3d m = quadnav::math::magnetic_reference_ned(room, inc, dec);
  const Vector3d body = dcm_from_euler(0.0, 0.0, dec - room.psi_room_rad).transpose() * m;
  EXPECT_NEAR(body.x(), std::cos(inc), 1e-14);
  EXPECT_NEAR(body.y(), 0.0, 1e-14);
  EXPECT_NEAR(body.z(), std::sin(inc), 1e-14);
}

}  // namespace
