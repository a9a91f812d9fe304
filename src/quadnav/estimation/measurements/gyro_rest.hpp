#pragma once
// Zero-rate measurement at rest (real-data option of the AHRS; not in the thesis): while the
// vehicle is detected at rest the true rate is zero, so the gyro sample measures its bias,
// z = gyro = lambda + noise, h(x) = lambda, H = [0 I] on the bias states. It makes the bias
// converge in every still phase (as VQF's rest detection does) without needing the attitude.

#include <Eigen/Core>

namespace quadnav::estimation {

template <int N, int BiasIndex>
class GyroRestMeasurement {
 public:
  static constexpr int kDim = 3;
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Jacobian = Eigen::Matrix<double, kDim, N>;

  GyroRestMeasurement(const Eigen::Vector3d& variance, int kind) : variance_(variance), kind_(kind) {}

  /// h(x) on any scalar (the Jacobian suite differentiates it).
  template <typename T>
  Eigen::Matrix<T, kDim, 1> predict(const Eigen::Matrix<T, N, 1>& x) const {
    return x.template segment<3>(BiasIndex);
  }

  bool evaluate(const Eigen::Matrix<double, N, 1>& x, Vector& h, Jacobian& H) const {
    h = predict(x);
    H.setZero();
    H.template block<3, 3>(0, BiasIndex).setIdentity();
    return true;
  }
  Vector noise_variance() const { return variance_; }
  int kind() const { return kind_; }

 private:
  Eigen::Vector3d variance_;
  int kind_;
};

}  // namespace quadnav::estimation
