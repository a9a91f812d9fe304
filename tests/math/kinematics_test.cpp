// The specific force (5-4) of math/kinematics.hpp in each of its forms.

#include "quadnav/math/kinematics.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"

namespace quadnav::math {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kG = 9.806;

TEST(Kinematics, SpecificForceIsEquation5_4InEveryForm) {
  std::mt19937_64 rng(5);
  auto r = [&rng] { return 4.0 * uniform01(rng) - 2.0; };
  for (int trial = 0; trial < 200; ++trial) {
    const double phi = r(), theta = r() / 2.0, psi = 1.5 * r();
    const Vector3d V(r(), r(), r()), Vdot(r(), r(), r()), w(r(), r(), r());
    const Matrix3d R = dcm_from_euler(phi, theta, psi);
    const Eigen::Quaterniond q = quat_from_euler(phi, theta, psi);
    const double u = V.x(), v = V.y(), ww = V.z(), p = w.x(), qq = w.y(), rr = w.z();
    // (5-4) written out as the thesis prints it.
    const Vector3d thesis(Vdot.x() + qq * ww - rr * v + kG * std::sin(theta),
                          Vdot.y() + rr * u - p * ww - kG * std::cos(theta) * std::sin(phi),
                          Vdot.z() + p * v - qq * u - kG * std::cos(theta) * std::cos(phi));
    const Vector3d by_matrix = specific_force_body(Vdot, w, V, gravity_body(R, kG));
    const Vector3d by_quaternion = specific_force_body(Vdot, w, V, gravity_body(q, kG));
    const Vector3d by_ned = specific_force_body_from_ned(R, Vector3d(R * (Vdot + w.cross(V))), kG);
    EXPECT_LT((by_matrix - thesis).cwiseAbs().maxCoeff(), 1e-12) << trial;
    EXPECT_LT((by_quaternion - thesis).cwiseAbs().maxCoeff(), 1e-12) << trial;
    EXPECT_LT((by_ned - thesis).cwiseAbs().maxCoeff(), 1e-12) << trial;
    // R^T g_ned is the third row of (3-5) times g.
    EXPECT_LT((gravity_body(R, kG) - R.transpose() * gravity_ned(kG)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Kinematics, AtRestTheAccelerometerReadsMinusRTransposeG) {
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 200; ++trial) {
    const double phi = 3.0 * uniform01(rng) - 1.5, theta = 3.0 * uniform01(rng) - 1.5;
    const double psi = 6.0 * uniform01(rng) - 3.0;
    const Vector3d at_rest = specific_force_at_rest(phi, theta, kG);
    EXPECT_LT((at_rest + gravity_body(dcm_from_euler(phi, theta, psi), kG)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((specific_force_at_rest(quat_from_euler(phi, theta, psi), kG) - at_rest).cwiseAbs().maxCoeff(),
              1e-14);
    EXPECT_NEAR(at_rest.norm(), kG, 1e-12);
  }
  // Level: f = [0, 0, -g] (docs/conventions.md); nose up: +x reads +g sin(theta).
  EXPECT_EQ(specific_force_at_rest(0.0, 0.0, kG), Vector3d(0.0, 0.0, -kG));
  EXPECT_GT(specific_force_at_rest(0.0, 0.3, kG).x(), 0.0);
  EXPECT_LT(specific_force_at_rest(0.3, 0.0, kG).y(), 0.0);  // right side down: -y reads gravity
}

}  // namespace
}  // namespace quadnav::math
