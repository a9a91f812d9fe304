#pragma once
// Analytic partial derivatives of the Euler 3-2-1 kinematics shared by both filter models:
// dR/dphi, dR/dtheta, dR/dpsi of R_ned_body (3-5), and d(E w)/d(phi, theta) of the Euler-rate
// relation [phi_dot, theta_dot, psi_dot] = E(phi, theta) w (6-23a..c, 6-30j..l, corrected).

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace quadnav::estimation {

/// Sines and cosines of the three Euler angles, computed once per evaluation.
struct EulerTrig {
  double cph, sph, cth, sth, cps, sps;
  EulerTrig(double phi, double theta, double psi)
      : cph(std::cos(phi)), sph(std::sin(phi)), cth(std::cos(theta)), sth(std::sin(theta)),
        cps(std::cos(psi)), sps(std::sin(psi)) {}
};

/// R_ned_body (3-5) from precomputed trig.
inline Eigen::Matrix3d dcm(const EulerTrig& t) {
  Eigen::Matrix3d R;
  R << t.cth * t.cps, t.sph * t.sth * t.cps - t.cph * t.sps, t.cph * t.sth * t.cps + t.sph * t.sps,
      t.cth * t.sps, t.sph * t.sth * t.sps + t.cph * t.cps, t.cph * t.sth * t.sps - t.sph * t.cps,
      -t.sth, t.sph * t.cth, t.cph * t.cth;
  return R;
}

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

/// E(phi, theta) of (3-2) (= math::euler_rate_matrix) from precomputed trig.
inline Eigen::Matrix3d euler_rate_matrix(const EulerTrig& t) {
  const double tth = t.sth / t.cth;
  Eigen::Matrix3d E;
  E << 1.0, t.sph * tth, t.cph * tth,
      0.0, t.cph, -t.sph,
      0.0, t.sph / t.cth, t.cph / t.cth;
  return E;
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
