#pragma once
// Rotation vectors for the error-state AHRS (mekf_model.hpp): the exponential map of SO(3)
// (Rodrigues' formula) and its left Jacobian, after Sola, "Quaternion kinematics for the
// error-state Kalman filter" (2017), sec. 2.3 (the capitalised exponential map, Rodrigues) and
// ch. 4 (the Jacobians of SO(3)). A rotation vector phi is the axis times the angle; Exp(phi) the
// rotation it describes.
// Templated on the scalar, so the Jacobian suite differentiates through them.

#include <cmath>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

namespace so3_detail {
// Below this angle^2 the closed forms lose precision (1 - cos of a tiny angle); their Taylor
// series to second order are exact to double precision there, and keep the derivative at 0.
constexpr double kSmallAngle2 = 1e-10;

/// I + c1 [phi x] + c2 [phi x]^2 with (c1, c2) = closed(a, a^2) or, below kSmallAngle2, the
/// constants small: the form of both functions below.
template <typename T, class Closed>
math::Mat3<T> so3_series(const math::Vec3<T>& phi, double small1, double small2, Closed closed) {
  using std::sqrt;
  const math::Mat3<T> S = math::skew(phi);
  const T a2 = phi.squaredNorm();
  if (a2 < T(kSmallAngle2)) return math::Mat3<T>::Identity() + T(small1) * S + T(small2) * S * S;
  const auto [c1, c2] = closed(sqrt(a2), a2);
  return math::Mat3<T>::Identity() + c1 * S + c2 * S * S;
}
}  // namespace so3_detail

/// Exp(phi) = I + sin(a)/a [phi x] + (1 - cos a)/a^2 [phi x]^2, a = |phi| (Rodrigues).
template <typename T>
math::Mat3<T> rotation_from_vector(const math::Vec3<T>& phi) {
  return so3_detail::so3_series<T>(phi, 1.0, 0.5, [](const T& a, const T& a2) {
    using std::cos;
    using std::sin;
    return std::pair<T, T>(sin(a) / a, (T(1) - cos(a)) / a2);
  });
}

/// Left Jacobian J_l(phi): Exp(phi + e) = Exp(J_l(phi) e) Exp(phi) to first order in e,
/// J_l = I + (1 - cos a)/a^2 [phi x] + (a - sin a)/a^3 [phi x]^2 (the right Jacobian is
/// J_r(phi) = J_l(-phi)).
template <typename T>
math::Mat3<T> left_jacobian(const math::Vec3<T>& phi) {
  return so3_detail::so3_series<T>(phi, 0.5, 1.0 / 6.0, [](const T& a, const T& a2) {
    using std::cos;
    using std::sin;
    return std::pair<T, T>((T(1) - cos(a)) / a2, (a - sin(a)) / (a2 * a));
  });
}

/// The unit quaternion of Exp(phi): [cos(a/2), sin(a/2) phi / a].
inline Eigen::Quaterniond quaternion_from_vector(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const double half = 0.5 * a;
  // sin(a/2)/a -> 1/2 - a^2/48 near 0.
  const double s = a * a < so3_detail::kSmallAngle2 ? 0.5 - a * a / 48.0 : std::sin(half) / a;
  return Eigen::Quaterniond(std::cos(half), s * phi.x(), s * phi.y(), s * phi.z());
}

/// Log of a unit quaternion: the rotation vector of angle in [0, pi] (q and -q are the same
/// rotation).
inline Eigen::Vector3d vector_from_quaternion(const Eigen::Quaterniond& q_in) {
  const Eigen::Quaterniond q = q_in.w() < 0.0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const double n = q.vec().norm();
  if (n < 1e-12) return 2.0 * q.vec();
  return (2.0 * std::atan2(n, q.w()) / n) * q.vec();
}

/// d theta = R B(phi, theta) d eta: an Euler-angle error as the earth-frame rotation error of
/// R_true = Exp(d theta) R (B = math::body_rate_matrix maps Euler rates to body rates, R turns them
/// into the earth frame); the error-state filters' map from the Euler covariance they are given.
inline Eigen::Matrix3d rotation_error_from_euler_error(const Eigen::Vector3d& euler) {
  return math::dcm_from_euler(euler) * math::body_rate_matrix(euler(0), euler(1));
}

/// d eta = E(phi, theta) R^T d theta, the inverse of rotation_error_from_euler_error: the map to
/// the Euler view's covariance, which grows without bound near theta = +-90 deg.
inline Eigen::Matrix3d euler_error_from_rotation_error(const Eigen::Vector3d& euler, const Eigen::Matrix3d& R_ned_body) {
  return math::euler_rate_matrix(euler(0), euler(1)) * R_ned_body.transpose();
}

}  // namespace quadnav::estimation
