#pragma once
// The AHRS's static accelerometer measurement (6-27a..c): the specific force of a vehicle at rest,
// f = -R_ned_body^T g_ned = [g sin(theta), -g cos(theta) sin(phi), -g cos(theta) cos(phi)].
// The thesis notes (6-3-2) that this ignores the vehicle's acceleration and the accelerometer bias;
// in flight it is a wrong model, which is what the full filter fixes.

#include <cmath>

#include <Eigen/Core>

#include "quadnav/math/kinematics.hpp"

namespace quadnav::estimation {

template <int N, int AttitudeIndex>
class StaticAccelMeasurement {
 public:
  static constexpr int kDim = 3;
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Jacobian = Eigen::Matrix<double, kDim, N>;

  StaticAccelMeasurement(double gravity_m_s2, const Eigen::Vector3d& variance, int kind)
      : g_(gravity_m_s2), variance_(variance), kind_(kind) {}

  /// h(x) on any scalar (the Jacobian suite differentiates it): the specific force at rest.
  template <typename T>
  Eigen::Matrix<T, kDim, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    return math::specific_force_at_rest(x(AttitudeIndex), x(AttitudeIndex + 1), T(g_));  // (6-27a..c)
  }

  bool evaluate(const Eigen::Matrix<double, N, 1>& x, Vector& h, Jacobian& H) const {
    const double phi = x(AttitudeIndex), theta = x(AttitudeIndex + 1);
    const double cph = std::cos(phi), sph = std::sin(phi);
    const double cth = std::cos(theta), sth = std::sin(theta);
    h = predict(x);
    H.setZero();
    H.col(AttitudeIndex) << 0.0, -g_ * cth * cph, g_ * cth * sph;
    H.col(AttitudeIndex + 1) << g_ * cth, g_ * sth * sph, g_ * sth * cph;
    return true;
  }
  Vector noise_variance() const { return variance_; }
  int kind() const { return kind_; }

 private:
  double g_;
  Eigen::Vector3d variance_;
  int kind_;
};

}  // namespace quadnav::estimation
