#pragma once
// The magnetometer (6-27d..f = 6-34a..c) on the error-state full filter (nav_mekf_model.hpp): the
// normalised body field of the attitude Exp(dtheta) R_nominal,
//   h(x) = (Exp(dtheta) R_nominal)^T m_ned = R_nominal^T Exp(dtheta)^T m_ned,
//   dh/ddtheta = R_nominal^T Exp(dtheta)^T [m_ned x] J_l(dtheta)
// (Exp(dtheta + e)^T m = Exp(dtheta)^T Exp(-J_l e) m = Exp(dtheta)^T (m + [m x] J_l e) to first
// order, so3.hpp). At dtheta = 0, H = R^T [m_ned x]: the field constrains the two rotations about
// axes normal to it, never the one about m_ned itself. The same R (mag_var) as the Euler filter's
// MagMeasurement; a vector measurement: no angle wrap.

#include <Eigen/Core>

#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

template <int N, int AttitudeIndex>
class ErrorStateMagMeasurement {
 public:
  static constexpr int kDim = 3;
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Jacobian = Eigen::Matrix<double, kDim, N>;

  /// reference_ned: unit field in the room frame; variance: R diagonal (normalised units).
  ErrorStateMagMeasurement(const Eigen::Matrix3d& R_nominal, const Eigen::Vector3d& reference_ned,
                           const Eigen::Vector3d& variance, int kind)
      : R_nominal_(R_nominal), m_ned_(reference_ned), variance_(variance), kind_(kind) {}

  /// h(x) on any scalar (the Jacobian suite differentiates it).
  template <typename T>
  Eigen::Matrix<T, kDim, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    const math::Mat3<T> R = rotation_from_vector<T>(x.template segment<3>(AttitudeIndex)) * R_nominal_.cast<T>();
    return R.transpose() * m_ned_.template cast<T>();  // (6-27d..f)
  }

  bool evaluate(const Eigen::Matrix<double, N, 1>& x, Vector& h, Jacobian& H) const {
    const Eigen::Vector3d dtheta = x.template segment<3>(AttitudeIndex);
    const Eigen::Matrix3d Et = rotation_from_vector<double>(dtheta).transpose();
    h = R_nominal_.transpose() * (Et * m_ned_);
    H.setZero();
    H.template block<3, 3>(0, AttitudeIndex) =
        R_nominal_.transpose() * Et * math::skew(m_ned_) * left_jacobian<double>(dtheta);
    return true;
  }
  Vector noise_variance() const { return variance_; }
  int kind() const { return kind_; }

 private:
  Eigen::Matrix3d R_nominal_;
  Eigen::Vector3d m_ned_;
  Eigen::Vector3d variance_;
  int kind_;
};

}  // namespace quadnav::estimation
