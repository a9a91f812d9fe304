#pragma once
// Analytic partial derivatives of the Euler 3-2-1 kinematics shared by both filter models:
// dR/dphi, dR/dtheta, dR/dpsi of R_ned_body (3-5), and d(E w)/d(phi, theta) of the Euler-rate
// relation [phi_dot, theta_dot, psi_dot] = E(phi, theta) w (6-23a..c, 6-30j..l, corrected).
// R and E themselves are math::dcm_from_euler and math::euler_rate_matrix; these hand-written
// partials are checked against automatic differentiation of those (tests/estimation/
// jacobian_suite_test.cpp).

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

/// The trig of the Euler angles, computed once per evaluation (math/rotation.hpp, which also
/// builds R_ned_body (3-5) and E (3-2) from it).
using EulerTrig = math::EulerTrig<double>;

/// {dR/dphi, dR/dtheta, dR/dpsi} of R_ned_body (3-5), in closed form.
inline std::array<Eigen::Matrix3d, 3> dcm_partials(const EulerTrig& t) {
  std::array<Eigen::Matrix3d, 3> d;
  d[0] << 0.0, t.cph * t.sth * t.cps + t.sph * t.sps, -t.sph * t.sth * t.cps + t.cph * t.sps,
      0.0, t.cph * t.sth * t.sps - t.sph * t.cps, -t.sph * t.sth * t.sps - t.cph * t.cps,
      0.0, t.cph * t.cth, -t.sph * t.cth;
  d[1] << -t.sth * t.cps, t.sph * t.cth * t.cps, t.cph * t.cth * t.cps,
      -t.sth * t.sps, t.sph * t.cth * t.sps, t.cph * t.cth * t.sps,
      -t.cth, -t.sph * t.sth, -t.cph * t.sth;
  d[2] << -t.cth * t.sps, -t.sph * t.sth * t.sps - t.cph * t.cps, -t.cph * t.sth * t.sps + t.sph * t.cps,
      t.cth * t.cps, t.sph * t.sth * t.cps - t.cph * t.sps, t.cph * t.sth * t.cps + t.sph * t.sps,
      0.0, 0.0, 0.0;
  return d;
}

inline std::array<Eigen::Matrix3d, 3> dcm_partials(double phi, double theta, double psi) {
  return dcm_partials(EulerTrig(phi, theta, psi));
}

/// d(E(phi, theta) w)/d[phi, theta, psi] (3 x 3; the psi column is zero), with
/// phi_dot = p + sin(phi) tan(theta) q + cos(phi) tan(theta) r,
/// theta_dot = cos(phi) q - sin(phi) r,
/// psi_dot = (sin(phi) q + cos(phi) r) / cos(theta).
inline Eigen::Matrix3d euler_rate_jacobian(const EulerTrig& t, const Eigen::Vector3d& w) {
  const double tth = t.sth / t.cth;
  const double q = w(1), r = w(2);
  const double a = t.sph * q + t.cph * r;  // sin(phi) q + cos(phi) r
  const double b = t.cph * q - t.sph * r;  // cos(phi) q - sin(phi) r
  Eigen::Matrix3d J;
  J << b * tth, a / (t.cth * t.cth), 0.0,
      -a, 0.0, 0.0,
      b / t.cth, a * t.sth / (t.cth * t.cth), 0.0;
  return J;
}

inline Eigen::Matrix3d euler_rate_jacobian(double phi, double theta, const Eigen::Vector3d& w) {
  return euler_rate_jacobian(EulerTrig(phi, theta, 0.0), w);
}

}  // namespace quadnav::estimation
