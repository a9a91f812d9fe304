#pragma once
// Attitude conventions of quadnav (docs/conventions.md): earth frame NED, body frame
// FRD, Euler angles 3-2-1 (yaw psi about z, then pitch theta about y', then roll phi
// about x''). Euler vectors are ordered [phi, theta, psi] everywhere, as in the state
// vectors (6-22), (6-29). Every function is templated on the scalar so that the
// estimation models can differentiate through it.

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace quadnav::math {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// Index of each angle in an Euler vector.
enum EulerIndex : int { kPhi = 0, kTheta = 1, kPsi = 2 };

/// Sines and cosines of the three Euler angles, computed once where R, E and their partials are
/// all needed (the filters' models and their Jacobians, estimation/attitude_jacobians.hpp).
template <typename T>
struct EulerTrig {
  T cph, sph, cth, sth, cps, sps;
  EulerTrig(const T& phi, const T& theta, const T& psi) {
    using std::cos;
    using std::sin;
    cph = cos(phi);
    sph = sin(phi);
    cth = cos(theta);
    sth = sin(theta);
    cps = cos(psi);
    sps = sin(psi);
  }
};

/// R_ned_body from precomputed trig: rotates body-frame vectors into NED, V0 = R V (3-4). The
/// only place (3-5) is written out; every R_ned_body of Euler angles in quadnav comes from here.
template <typename T>
Mat3<T> dcm_from_euler(const EulerTrig<T>& t) {
  Mat3<T> R;
  R << t.cth * t.cps, t.sph * t.sth * t.cps - t.cph * t.sps, t.cph * t.sth * t.cps + t.sph * t.sps,  // (3-5) row 1
      t.cth * t.sps, t.sph * t.sth * t.sps + t.cph * t.cps, t.cph * t.sth * t.sps - t.sph * t.cps,   // (3-5) row 2
      -t.sth, t.sph * t.cth, t.cph * t.cth;                                                        // (3-5) row 3
  return R;
}

/// R_ned_body(phi, theta, psi) of (3-5).
template <typename T>
Mat3<T> dcm_from_euler(const T& phi, const T& theta, const T& psi) {
  return dcm_from_euler(EulerTrig<T>(phi, theta, psi));
}

template <typename T>
Mat3<T> dcm_from_euler(const Vec3<T>& euler) {
  return dcm_from_euler(euler(kPhi), euler(kTheta), euler(kPsi));
}

/// Inverse of (3-5) on the principal branch: phi, psi in (-pi, pi], theta in [-pi/2, pi/2].
template <typename T>
Vec3<T> euler_from_dcm(const Mat3<T>& R_ned_body) {
  using std::asin;
  using std::atan2;
  const T s = R_ned_body(2, 0);
  // Clamp: rounding can push |R(2,0)| a few ulp above 1 at theta = +-90 deg.
  const T sth = s > T(1) ? T(1) : (s < T(-1) ? T(-1) : s);
  return Vec3<T>(atan2(R_ned_body(2, 1), R_ned_body(2, 2)), -asin(sth),
                 atan2(R_ned_body(1, 0), R_ned_body(0, 0)));
}

/// Unit quaternion q_ned_body (scalar first in Eigen's constructor) equal to (3-5).
template <typename T>
Eigen::Quaternion<T> quat_from_euler(const T& phi, const T& theta, const T& psi) {
  using std::cos;
  using std::sin;
  const T c1 = cos(psi / T(2)), s1 = sin(psi / T(2));
  const T c2 = cos(theta / T(2)), s2 = sin(theta / T(2));
  const T c3 = cos(phi / T(2)), s3 = sin(phi / T(2));
  // q = q_z(psi) * q_y(theta) * q_x(phi)
  return Eigen::Quaternion<T>(c1 * c2 * c3 + s1 * s2 * s3, c1 * c2 * s3 - s1 * s2 * c3,
                              c1 * s2 * c3 + s1 * c2 * s3, s1 * c2 * c3 - c1 * s2 * s3);
}

template <typename T>
Eigen::Quaternion<T> quat_from_euler(const Vec3<T>& euler) {
  return quat_from_euler(euler(kPhi), euler(kTheta), euler(kPsi));
}

/// Euler angles of a unit quaternion q_ned_body.
template <typename T>
Vec3<T> euler_from_quat(const Eigen::Quaternion<T>& q) {
  using std::asin;
  using std::atan2;
  const T w = q.w(), x = q.x(), y = q.y(), z = q.z();
  T s = T(2) * (w * y - x * z);
  s = s > T(1) ? T(1) : (s < T(-1) ? T(-1) : s);
  return Vec3<T>(atan2(T(2) * (w * x + y * z), T(1) - T(2) * (x * x + y * y)), asin(s),
                 atan2(T(2) * (w * z + x * y), T(1) - T(2) * (y * y + z * z)));
}

namespace detail {
/// The entries of E (3-2), the one place they are written, from cos/sin(phi), cos(theta) and
/// tan(theta); the two public forms below differ only in how tan(theta) is obtained.
template <typename T>
Mat3<T> euler_rate_matrix(const T& cph, const T& sph, const T& cth, const T& tth) {
  Mat3<T> E;
  E << T(1), sph * tth, cph * tth,    // (3-2) row 3: phi_dot
      T(0), cph, -sph,                // (3-2) row 2: theta_dot
      T(0), sph / cth, cph / cth;     // (3-2) row 1: psi_dot
  return E;
}
}  // namespace detail

/// E(phi, theta): [phi_dot, theta_dot, psi_dot] = E * [p, q, r]. This is N of (3-2) with its
/// rows reordered to the [phi, theta, psi] order used here. Singular at theta = +-pi/2.
/// tan(theta) by std::tan (the AHRS model, the controller).
template <typename T>
Mat3<T> euler_rate_matrix(const T& phi, const T& theta) {
  using std::cos;
  using std::sin;
  using std::tan;
  return detail::euler_rate_matrix(T(cos(phi)), T(sin(phi)), T(cos(theta)), T(tan(theta)));
}

/// The same E from trig already computed, tan(theta) = sin(theta) / cos(theta) (the navigation
/// model, which has the sines and cosines for R anyway). It can differ from the std::tan form in
/// the last bit; both are kept because each filter's output is pinned bit for bit.
template <typename T>
Mat3<T> euler_rate_matrix(const EulerTrig<T>& t) {
  return detail::euler_rate_matrix(t.cph, t.sph, t.cth, T(t.sth / t.cth));
}

/// Inverse of euler_rate_matrix: [p, q, r] = E^-1 [phi_dot, theta_dot, psi_dot]. Never singular.
template <typename T>
Mat3<T> body_rate_matrix(const T& phi, const T& theta) {
  using std::cos;
  using std::sin;
  const T cph = cos(phi), sph = sin(phi);
  const T cth = cos(theta), sth = sin(theta);
  Mat3<T> W;
  W << T(1), T(0), -sth,
      T(0), cph, sph * cth,
      T(0), -sph, cph * cth;
  return W;
}

/// Skew-symmetric cross-product matrix: skew(a) * b = a x b.
template <typename T>
Mat3<T> skew(const Vec3<T>& a) {
  Mat3<T> S;
  S << T(0), -a(2), a(1), a(2), T(0), -a(0), -a(1), a(0), T(0);
  return S;
}

/// Wraps an angle to [-pi, pi).
inline double wrap_pi(double angle_rad) {
  constexpr double kPi = std::numbers::pi;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad + kPi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - kPi;
}

/// Wraps an angle to [0, 2 pi).
inline double wrap_two_pi(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a;
}

constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

/// Quaternion kinematics q_dot = 1/2 q (x) [0, w_body], as 4 coefficients (w, x, y, z).
template <typename T>
Eigen::Matrix<T, 4, 1> quat_derivative(const Eigen::Quaternion<T>& q, const Vec3<T>& rate_body) {
  const T w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const T p = rate_body(0), qq = rate_body(1), r = rate_body(2);
  Eigen::Matrix<T, 4, 1> d;
  d << T(0.5) * (-x * p - y * qq - z * r), T(0.5) * (w * p + y * r - z * qq),
      T(0.5) * (w * qq + z * p - x * r), T(0.5) * (w * r + x * qq - y * p);
  return d;
}

/// The attitude error of the BROAD benchmark (Laidig, Caruso, Cereatti, Seel 2021; the metric of
/// ../shared/data/broad/README.md): the error quaternion in the earth frame e = q_est q_ref^-1, its
/// whole angle, its heading part (the rotation about the vertical, e's z and w) and its inclination
/// part (the rest). Angles in [0, pi] [rad].
struct EarthAttitudeError {
  double total_rad{0.0};
  double heading_rad{0.0};
  double inclination_rad{0.0};
};
inline EarthAttitudeError attitude_error_earth(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_ref) {
  const Eigen::Quaterniond e = q_est * q_ref.conjugate();
  EarthAttitudeError out;
  out.total_rad = 2.0 * std::acos(std::min(1.0, std::abs(e.w())));
  out.heading_rad = 2.0 * std::atan(std::abs(e.z() / e.w()));
  out.inclination_rad = 2.0 * std::acos(std::min(1.0, std::sqrt(e.w() * e.w() + e.z() * e.z())));
  return out;
}

}  // namespace quadnav::math
