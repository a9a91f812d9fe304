#pragma once
// The specific force (5-4), what an accelerometer measures: f = a - g in body axes, the inertial
// acceleration minus gravity (docs/conventions.md: at rest and level f = [0, 0, -g]). The thesis
// writes it as
//   A = V_dot + w x V + g [sin(theta), -cos(theta) sin(phi), -cos(theta) cos(phi)]     (5-4)
// with V_dot + w x V the inertial acceleration in body axes and the last term -R_ned_body^T g_ned
// (3-5). This file is the only place quadnav writes it; the simulator, the onboard flight, the
// filters' static accelerometer model (6-27a..c), the calibration's static segment (8-1) and the
// observability along a flight all call it. Templated on the scalar like rotation.hpp.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/math/rotation.hpp"

namespace quadnav::math {

/// Gravity in the earth frame, g_ned = [0, 0, g] (z down).
template <typename T>
Vec3<T> gravity_ned(const T& g) {
  return Vec3<T>(T(0), T(0), g);
}

/// Gravity in body axes, R_ned_body^T g_ned = g (third row of (3-5))^T
/// = g [-sin(theta), sin(phi) cos(theta), cos(phi) cos(theta)].
template <typename T>
Vec3<T> gravity_body(const Mat3<T>& R_ned_body, const T& g) {
  return g * R_ned_body.row(2).transpose();
}

/// The same rotated by the attitude quaternion itself (q* g_ned q), for the simulator's truth,
/// which integrates q. Equal to the matrix form to rounding, not bit for bit: the simulator's
/// logs are pinned to this form.
template <typename T>
Vec3<T> gravity_body(const Eigen::Quaternion<T>& q_ned_body, const T& g) {
  return q_ned_body.conjugate() * gravity_ned(g);
}

/// Specific force (5-4) from the body-frame motion: f = V_dot + w x V - R^T g_ned, with
/// gravity_body = R^T g_ned from either gravity_body() above.
template <typename T>
Vec3<T> specific_force_body(const Vec3<T>& velocity_dot_body, const Vec3<T>& rate_body,
                            const Vec3<T>& velocity_body, const Vec3<T>& gravity_body) {
  return velocity_dot_body + rate_body.cross(velocity_body) - gravity_body;  // (5-4)
}

/// Specific force (5-4) from the acceleration in the earth frame: f = R^T (a_ned - g_ned), since
/// V_dot + w x V = R^T a_ned.
template <typename T>
Vec3<T> specific_force_body_from_ned(const Mat3<T>& R_ned_body, const Vec3<T>& acceleration_ned,
                                     const T& g) {
  return R_ned_body.transpose() * (acceleration_ned - gravity_ned(g));  // (5-4)
}

/// Specific force at rest (V_dot = w x V = 0): the gravity column of (5-4),
/// f = -R^T g_ned = g [sin(theta), -cos(theta) sin(phi), -cos(theta) cos(phi)]; the static
/// accelerometer model of the AHRS (6-27a..c) and the static segment of the calibration (8-1).
template <typename T>
Vec3<T> specific_force_at_rest(const T& phi, const T& theta, const T& g) {
  using std::cos;
  using std::sin;
  const T cph = cos(phi), sph = sin(phi);
  const T cth = cos(theta), sth = sin(theta);
  return Vec3<T>(g * sth, -g * cth * sph, -g * cth * cph);  // (5-4), (6-27a..c), (8-1)
}

/// The same from R_ned_body: -R^T g_ned.
template <typename T>
Vec3<T> specific_force_at_rest(const Mat3<T>& R_ned_body, const T& g) {
  return -gravity_body(R_ned_body, g);
}

/// The same from the attitude quaternion: q* [0, 0, -g] q (the simulator's vehicle held still).
template <typename T>
Vec3<T> specific_force_at_rest(const Eigen::Quaternion<T>& q_ned_body, const T& g) {
  return q_ned_body.conjugate() * gravity_ned(T(-g));
}

}  // namespace quadnav::math
