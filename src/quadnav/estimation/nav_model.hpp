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

static_assert(ProcessModel<NavModel>);

}  // namespace quadnav::estimation
