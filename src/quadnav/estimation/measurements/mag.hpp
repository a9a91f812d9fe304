#pragma once
// Magnetometer measurement (6-27d..f = 6-34a..c): the normalised body-frame field
// h = R_ned_body^T m_ned with m_ned the physical unit reference field in the room frame
// (math::magnetic_reference_ned). The thesis writes R(phi, theta, psi + psi_room)^T M0 with M0 of
// (5-7) = diag(-1, -1, 1) m_ned rotated by psi_room; both give the same body vector up to the sign
// convention of (5-7) (docs/estimation.md). A vector measurement: no angle wrap.

#include <array>

#include <Eigen/Core>

#include "quadnav/estimation/attitude_jacobians.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

template <int N, int AttitudeIndex>
class MagMeasurement {
 public:
  static constexpr int kDim = 3;
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Jacobian = Eigen::Matrix<double, kDim, N>;

  /// reference_ned: unit field in the room frame; variance: R diagonal (normalised units).
  MagMeasurement(const Eigen::Vector3d& reference_ned, const Eigen::Vector3d& variance, int kind)
      : m_ned_(reference_ned), variance_(variance), kind_(kind) {}

  /// h(x) on any scalar (the Jacobian suite differentiates it).
  template <typename T>
  Eigen::Matrix<T, kDim, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    return field_body(math::EulerTrig<T>(x(AttitudeIndex), x(AttitudeIndex + 1), x(AttitudeIndex + 2)));
  }

  bool evaluate(const Eigen::Matrix<double, N, 1>& x, Vector& h, Jacobian& H) const {
    const EulerTrig trig(x(AttitudeIndex), x(AttitudeIndex + 1), x(AttitudeIndex + 2));
    h = field_body(trig);
    const std::array<Eigen::Matrix3d, 3> dR = dcm_partials(trig);
    H.setZero();
    for (int k = 0; k < 3; ++k) {
      H.col(AttitudeIndex + k) = dR[static_cast<std::size_t>(k)].transpose() * m_ned_;
    }
    return true;
  }
  Vector noise_variance() const { return variance_; }
  int kind() const { return kind_; }
  const Eigen::Vector3d& reference_ned() const { return m_ned_; }

 private:
  template <typename T>
  math::Vec3<T> field_body(const math::EulerTrig<T>& trig) const {
    return math::dcm_from_euler(trig).transpose() * m_ned_.template cast<T>();  // (6-27d..f)
  }

  Eigen::Vector3d m_ned_;
  Eigen::Vector3d variance_;
  int kind_;
};

}  // namespace quadnav::estimation
