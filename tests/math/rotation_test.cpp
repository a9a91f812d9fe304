#include "quadnav/math/rotation.hpp"

#include <random>

#include <gtest/gtest.h>

namespace quadnav::math {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d random_euler(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {3.1 * u(rng), 1.5 * u(rng), 3.1 * u(rng)};
}

TEST(Rotation, DcmIsProperOrthogonalAndMatchesElementaryRotations) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 200; ++k) {
    const Vector3d e = random_euler(rng);
    const Matrix3d R = dcm_from_euler(e);
    EXPECT_LT((R * R.transpose() - Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    // 3-2-1: R = Rz(psi) Ry(theta) Rx(phi), active rotations body -> NED (3-5).
    const Matrix3d ref = (Eigen::AngleAxisd(e(kPsi), Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(e(kTheta), Vector3d::UnitY()) *
                          Eigen::AngleAxisd(e(kPhi), Vector3d::UnitX()))
                             .toRotationMatrix();
    EXPECT_LT((R - ref).norm(), 1e-14);
  }
}

TEST(Rotation, SignsOfTheConvention) {
  // Nose up (theta > 0): the body x axis points up, i.e. negative NED z.
  EXPECT_LT(dcm_from_euler(0.0, 0.3, 0.0)(2, 0), 0.0);
  // Right wing down (phi > 0): body y axis points down (+z NED).
  EXPECT_GT(dcm_from_euler(0.3, 0.0, 0.0)(2, 1), 0.0);
  // Yaw right (psi > 0): body x axis turns from north toward east.
  EXPECT_GT(dcm_from_euler(0.0, 0.0, 0.3)(1, 0), 0.0);
}

TEST(Rotation, EulerDcmQuaternionRoundTrips) {
  std::mt19937_64 rng(2);
  for (int k = 0; k < 500; ++k) {
    const Vector3d e = random_euler(rng);
    const Vector3d e1 = euler_from_dcm(dcm_from_euler(e));
    EXPECT_LT((e1 - e).norm(), 1e-12);
    const Eigen::Quaterniond q = quat_from_euler(e);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((q.toRotationMatrix() - dcm_from_euler(e)).norm(), 1e-14);
    EXPECT_LT((euler_from_quat(q) - e).norm(), 1e-12);
  }
}

TEST(Rotation, EulerRatesMatchFiniteDifferenceOfTheDcm) {
  // R_dot = R skew(w) for body rates w. Move the Euler angles by E(phi,theta) w dt and compare
  // the finite-difference derivative of R with R skew(w).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 200; ++k) {
    Vector3d e = random_euler(rng);
    e(kTheta) *= 0.9;
    const Vector3d w(u(rng), u(rng), u(rng));
    const Vector3d e_dot = euler_rate_matrix(e(kPhi), e(kTheta)) * w;
    const double h = 1e-6;
    const Matrix3d R_dot_fd = (dcm_from_euler(Vector3d(e + h * e_dot)) - dcm_from_euler(Vector3d(e - h * e_dot))) / (2 * h);
    const Matrix3d R_dot = dcm_from_euler(e) * skew(w);
    EXPECT_LT((R_dot_fd - R_dot).norm(), 1e-6 * (1.0 + R_dot.norm())) << "k=" << k;
    // body_rate_matrix inverts euler_rate_matrix.
    EXPECT_LT((body_rate_matrix(e(kPhi), e(kTheta)) * e_dot - w).norm(), 1e-12 * (1 + w.norm()));
  }
}

TEST(Rotation, QuaternionDerivativeMatchesDcmDerivative) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Quaterniond q = quat_from_euler(random_euler(rng));
    const Vector3d w(u(rng), u(rng), u(rng));
    const Eigen::Vector4d d = quat_derivative(q, w);
    const double h = 1e-6;
    Eigen::Quaterniond qp(q.w() + h * d(0), q.x() + h * d(1), q.y() + h * d(2), q.z() + h * d(3));
    Eigen::Quaterniond qm(q.w() - h * d(0), q.x() - h * d(1), q.y() - h * d(2), q.z() - h * d(3));
    const Matrix3d R_dot_fd = (qp.toRotationMatrix() - qm.toRotationMatrix()) / (2 * h);
    EXPECT_LT((R_dot_fd - q.toRotationMatrix() * skew(w)).norm(), 1e-6);
  }
}

TEST(Rotation, WrapPi) {
  EXPECT_DOUBLE_EQ(wrap_pi(0.5), 0.5);
  EXPECT_NEAR(wrap_pi(3 * std::numbers::pi + 0.25), -std::numbers::pi + 0.25, 1e-12);
  EXPECT_NEAR(wrap_pi(-3 * std::numbers::pi - 0.25), std::numbers::pi - 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_pi(std::numbers::pi), -std::numbers::pi);  // half-open [-pi, pi)
  EXPECT_NEAR(wrap_two_pi(-0.5), 2 * std::numbers::pi - 0.5, 1e-12);
  for (double a = -20; a < 20; a += 0.37) {
    const double w = wrap_pi(a);
    EXPECT_GE(w, -std::numbers::pi);
    EXPECT_LT(w, std::numbers::pi);
    EXPECT_NEAR(std::remainder(w - a, 2 * std::numbers::pi), 0.0, 1e-12);
  }
}


TEST(AttitudeErrorEarth, SplitsAYawFromATilt) {
  // The BROAD metric: a pure heading error is all heading, a pure tilt all inclination, and the
  // total is the whole angle whatever the reference attitude.
  const Eigen::Quaterniond ref = quat_from_euler(Eigen::Vector3d(0.3, -0.2, 1.1));
  const Eigen::Quaterniond yawed = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())) * ref;
  const EarthAttitudeError y = attitude_error_earth(yawed, ref);
  EXPECT_NEAR(y.total_rad, 0.2, 1e-12);
  EXPECT_NEAR(y.heading_rad, 0.2, 1e-12);
  EXPECT_NEAR(y.inclination_rad, 0.0, 1e-7);  // acos near 1: sqrt of the rounding
  const Eigen::Quaterniond tilted =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 1, 0).normalized())) * ref;
  const EarthAttitudeError t = attitude_error_earth(tilted, ref);
  EXPECT_NEAR(t.total_rad, 0.1, 1e-12);
  EXPECT_NEAR(t.heading_rad, 0.0, 1e-12);
  EXPECT_NEAR(t.inclination_rad, 0.1, 1e-12);
  // q and -q are one attitude.
  EXPECT_NEAR(attitude_error_earth(Eigen::Quaterniond(-tilted.coeffs()), ref).total_rad, 0.1, 1e-12);
}

}  // namespace
}  // namespace quadnav::math
