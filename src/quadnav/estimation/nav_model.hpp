#pragma once
// The 15-state navigation process model (6-29...6-32):
//   x = [x y z | u v w | lambda_Ax lambda_Ay lambda_Az | phi theta psi | lambda_p lambda_q lambda_r]
//   u = [p_m q_m r_m A_xm A_ym A_zm] (gyro and accelerometer as inputs, 6-31)
//   w = [w_p w_q w_r | w_lambda_p w_lambda_q w_lambda_r | w_Ax w_Ay w_Az | w_lambda_Ax ...] (6-32)
// With omega = gyro - lambda_g - w_g and f = acc - lambda_A - w_A (5-2, 5-5):
//   p_dot      = R_ned_body V                                  (6-30a..c)
//   V_dot      = f - omega x V + R^T g_ned, g_ned = [0 0 g]    (6-30d..f)
//   lambda_A_dot = w_lambda_A                                  (6-30g..i)
//   eta_dot    = E(phi, theta) omega                           (6-30j..l; (6-30k) corrected)
//   lambda_g_dot = w_lambda_g                                  (6-30m..o)

#include <Eigen/Core>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

/// Index of each navigation state (6-29).
enum NavIndex : int {
  kNavX = 0, kNavY, kNavZ,
  kNavU, kNavV, kNavW,
  kNavBiasAx, kNavBiasAy, kNavBiasAz,
  kNavPhi, kNavTheta, kNavPsi,
  kNavBiasP, kNavBiasQ, kNavBiasR
};
/// Index of each input (6-31).
enum NavInputIndex : int { kNavInputGyro = 0, kNavInputAcc = 3 };
/// Index of each process-noise component (6-32).
enum NavNoiseIndex : int {
  kNavNoiseGyro = 0, kNavNoiseGyroWalk = 3, kNavNoiseAcc = 6, kNavNoiseAccWalk = 9
};

class NavModel : public ModelTraits<15, 6, 12> {
 public:
  static constexpr int kPositionIndex = kNavX;
  static constexpr int kAttitudeIndex = kNavPhi;

  NavModel() { psd_.setZero(); }
  /// psd: diagonal of Qc ordered as w (6-32); gravity g (App. A-1: 9.806 m/s^2).
  NavModel(const NoiseVector& psd, double gravity_m_s2) : psd_(psd), gravity_m_s2_(gravity_m_s2) {}

  /// f(x, u, w) of (6-30) on any scalar: double for the filters, automatic differentiation for
  /// the Jacobian suite (tests/estimation/jacobian_suite_test.cpp), which checks F and G of
  /// jacobians() against it.
  template <typename T>
  Eigen::Matrix<T, 15, 1> derivative(const Eigen::Matrix<T, 15, 1>& x, const Eigen::Matrix<T, 6, 1>& u,
                                     const Eigen::Matrix<T, 12, 1>& w) const;
  /// f(x, u, w) in double (the template above; arguments may be Eigen expressions).
  StateVector derivative(const StateVector& x, const InputVector& u, const NoiseVector& w) const;
  void jacobians(const StateVector& x, const InputVector& u, StateMatrix& F, NoiseMatrix& G) const;
  /// f(x, u, 0), F and G from one evaluation of the trig (the engine's fast Euler path).
  void derivative_and_jacobians(const StateVector& x, const InputVector& u, StateVector& xd,
                                StateMatrix& F, NoiseMatrix& G) const;
  NoiseVector noise_psd() const { return psd_; }
  void set_noise_psd(const NoiseVector& psd) { psd_ = psd; }
  double gravity_m_s2() const { return gravity_m_s2_; }
  /// Wraps phi and psi to [-pi, pi).
  void normalise(StateVector& x) const;

 private:
  NoiseVector psd_;
  double gravity_m_s2_{9.806};  // App. A-1
};

template <typename T>
Eigen::Matrix<T, 15, 1> NavModel::derivative(const Eigen::Matrix<T, 15, 1>& x,
                                             const Eigen::Matrix<T, 6, 1>& u,
                                             const Eigen::Matrix<T, 12, 1>& w) const {
  const math::EulerTrig<T> trig(x(kNavPhi), x(kNavTheta), x(kNavPsi));
  const math::Mat3<T> R = math::dcm_from_euler(trig);
  const math::Vec3<T> V = x.template segment<3>(kNavU);
  const math::Vec3<T> rate = u.template segment<3>(kNavInputGyro) - x.template segment<3>(kNavBiasP) -
                             w.template segment<3>(kNavNoiseGyro);  // (5-2)
  const math::Vec3<T> force = u.template segment<3>(kNavInputAcc) - x.template segment<3>(kNavBiasAx) -
                              w.template segment<3>(kNavNoiseAcc);  // (5-5)
  const math::Vec3<T> gravity_body = math::gravity_body(R, T(gravity_m_s2_));  // R^T g_ned
  Eigen::Matrix<T, 15, 1> xd;
  xd.template segment<3>(kNavX) = R * V;                                             // (6-30a..c)
  xd.template segment<3>(kNavU) = force - rate.cross(V) + gravity_body;              // (6-30d..f)
  xd.template segment<3>(kNavBiasAx) = w.template segment<3>(kNavNoiseAccWalk);      // (6-30g..i)
  xd.template segment<3>(kNavPhi) = math::euler_rate_matrix(trig) * rate;            // (6-30j..l)
  xd.template segment<3>(kNavBiasP) = w.template segment<3>(kNavNoiseGyroWalk);      // (6-30m..o)
  return xd;
}

static_assert(ProcessModel<NavModel>);

}  // namespace quadnav::estimation
