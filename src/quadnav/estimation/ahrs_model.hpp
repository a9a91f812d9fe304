#pragma once
// The AHRS process model (6-22...6-25): x = [phi theta psi lambda_p lambda_q lambda_r], the gyro
// as input, w = [w_p w_q w_r w_lambda_p w_lambda_q w_lambda_r].
//   [phi_dot theta_dot psi_dot] = E(phi, theta) (gyro - lambda - w_gyro)   (6-23a..c; (6-23b)
//                                  corrected: theta_dot = cos(phi) q - sin(phi) r)
//   lambda_dot = w_lambda                                                  (6-23d..f)

#include <Eigen/Core>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

/// Index of each AHRS state (6-22).
enum AhrsIndex : int { kAhrsPhi = 0, kAhrsTheta, kAhrsPsi, kAhrsBiasP, kAhrsBiasQ, kAhrsBiasR };
/// Index of each AHRS process-noise component (6-25).
enum AhrsNoiseIndex : int { kAhrsNoiseGyro = 0, kAhrsNoiseGyroWalk = 3 };

class AhrsModel : public ModelTraits<6, 3, 6> {
 public:
  static constexpr int kAttitudeIndex = kAhrsPhi;

  AhrsModel() { psd_.setZero(); }
  /// psd: diagonal of the continuous-time noise spectral density Qc, ordered as w (6-25).
  explicit AhrsModel(const NoiseVector& psd) : psd_(psd) {}

  /// f(x, u, w) of (6-23) on any scalar: double for the filter, automatic differentiation for
  /// the Jacobian suite (tests/estimation/jacobian_suite_test.cpp).
  template <typename T>
  Eigen::Matrix<T, 6, 1> derivative(const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 3, 1>& gyro_rad_s,
                                    const Eigen::Matrix<T, 6, 1>& w) const;
  /// f(x, u, w) in double (the template above; arguments may be Eigen expressions).
  StateVector derivative(const StateVector& x, const InputVector& gyro_rad_s,
                         const NoiseVector& w) const;
  void jacobians(const StateVector& x, const InputVector& gyro_rad_s, StateMatrix& F,
                 NoiseMatrix& G) const;
  NoiseVector noise_psd() const { return psd_; }
  void set_noise_psd(const NoiseVector& psd) { psd_ = psd; }
  /// Wraps phi and psi to [-pi, pi).
  void normalise(StateVector& x) const;

 private:
  NoiseVector psd_;
};

template <typename T>
Eigen::Matrix<T, 6, 1> AhrsModel::derivative(const Eigen::Matrix<T, 6, 1>& x,
                                             const Eigen::Matrix<T, 3, 1>& gyro_rad_s,
                                             const Eigen::Matrix<T, 6, 1>& w) const {
  const math::Vec3<T> rate =
      gyro_rad_s - x.template segment<3>(kAhrsBiasP) - w.template segment<3>(kAhrsNoiseGyro);  // (5-2)
  Eigen::Matrix<T, 6, 1> xd;
  xd.template segment<3>(kAhrsPhi) = math::euler_rate_matrix(x(kAhrsPhi), x(kAhrsTheta)) * rate;  // (6-23a..c)
  xd.template segment<3>(kAhrsBiasP) = w.template segment<3>(kAhrsNoiseGyroWalk);                // (6-23d..f)
  return xd;
}

static_assert(ProcessModel<AhrsModel>);

}  // namespace quadnav::estimation
