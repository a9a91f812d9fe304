#pragma once
// The error-state (multiplicative) navigation model (`full.formulation: mekf`; not in the thesis):
// the 15-state counterpart of mekf_model.hpp. The nominal position p, velocity v (NED), the
// accelerometer bias lambda_A, the attitude as a unit quaternion q_ned_body and the gyro bias
// lambda_g are held outside the filter (FullFilter); the filter estimates their error,
//   x = [dp (3) | dv (3) | dlambda_A (3) | dtheta (3, earth frame) | dlambda_g (3)],
//   p_true = p + dp, v_true = v + dv, lambda_true = lambda + dlambda,
//   R_true = Exp(dtheta) R_nominal,
// Sola, "Quaternion kinematics for the error-state Kalman filter" (2017), ch. 7 (the global
// angular error). The layout matches the Euler state (6-29) slot for slot (kNavX, kNavU,
// kNavBiasAx, kNavPhi, kNavBiasP), and the noise vector is the thesis's w (6-32), so the same
// FullTuning (Q and the initial sigmas) drives either formulation.
//
// Velocity frame: NED, not the thesis's body frame (6-30d..f). With the velocity in the earth frame
// the error kinematics lose the -omega x V term and its gyro-noise input -[V x] w_g (G of
// nav_model.cpp), the attitude error enters the velocity only through the rotated specific force,
// and the position error is the integral of the velocity error (the ranges measure NED positions):
// F is nilpotent, so the engine's covariance series is exact after four terms. The body velocity of
// the Euler view (state()) is R^T v.
//
// Derivation (replacing (6-30) and the F, G of (6-14), (6-15) built on it; the thesis's
// linearisation (5-4)/(6-4) of the Euler kinematics is singular at theta = +-90 deg, E(phi, theta)
// (3-2)). With omega = gyro - lambda_g - w_g, f = acc - lambda_A - w_A (5-2, 5-5) for the truth and
// the noise-free, nominal-bias versions for the nominal:
//   p_dot = v,  v_dot = R f + g_ned,  R_dot = R [omega x],  lambda_dot = w_lambda.
// Subtracting the nominal from the truth:
//   dp_dot = dv
//   dv_dot = Exp(dtheta) R (f - dlambda_A - w_A) - R f          (g_ned cancels)
//          = -[(R f) x] dtheta - R dlambda_A - R w_A             (first order)
//   dtheta_dot = -R (dlambda_g + w_g)                            (as mekf_model.hpp: d/dt Exp(dtheta)
//                = Exp(dtheta) [(R (omega_true - omega)) x], first order in dtheta)
//   dlambda_A_dot = w_lambda_A,  dlambda_g_dot = w_lambda_g.
// derivative() below keeps dv_dot exact in dtheta and dlambda_A (the rotated specific force is the
// one term that is not already linear), so the Jacobian suite checks its linearisation; F and G of
// jacobians() are its exact Jacobians at any x, and at x = 0 (where the engine evaluates them: the
// filter resets the error after every update) they are the first-order model above.

#include <Eigen/Core>

#include "quadnav/estimation/ekf.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

class NavMekfModel : public ModelTraits<15, 6, 12> {
 public:
  NavMekfModel() {
    psd_.setZero();
    R_nominal_.setIdentity();
    force_body_.setZero();
  }
  /// psd: diagonal of Qc in the order of (6-32), as NavModel.
  explicit NavMekfModel(const NoiseVector& psd) : psd_(psd) {
    R_nominal_.setIdentity();
    force_body_.setZero();
  }

  /// The nominal at which F and G are evaluated: the attitude R_ned_body (the filter sets the
  /// step's mid-point attitude) and the bias-corrected specific force acc - lambda_A (body).
  void set_nominal(const Eigen::Matrix3d& R_ned_body, const Eigen::Vector3d& force_body) {
    R_nominal_ = R_ned_body;
    force_body_ = force_body;
  }
  const Eigen::Matrix3d& nominal_attitude() const { return R_nominal_; }
  const Eigen::Vector3d& force_body() const { return force_body_; }

  /// f(x, u, w) of the error state on any scalar (the Jacobian suite differentiates it). u, the raw
  /// IMU sample, does not enter: the nominal carries it (set_nominal).
  template <typename T>
  Eigen::Matrix<T, 15, 1> derivative(const Eigen::Matrix<T, 15, 1>& x, const Eigen::Matrix<T, 6, 1>& /*u*/,
                                     const Eigen::Matrix<T, 12, 1>& w) const {
    const math::Mat3<T> R = R_nominal_.cast<T>();
    const math::Vec3<T> f = force_body_.cast<T>();
    const math::Mat3<T> E = rotation_from_vector<T>(x.template segment<3>(kNavPhi));
    Eigen::Matrix<T, 15, 1> xd;
    xd.template segment<3>(kNavX) = x.template segment<3>(kNavU);
    xd.template segment<3>(kNavU) =
        E * (R * (f - x.template segment<3>(kNavBiasAx) - w.template segment<3>(kNavNoiseAcc))) - R * f;
    xd.template segment<3>(kNavBiasAx) = w.template segment<3>(kNavNoiseAccWalk);
    xd.template segment<3>(kNavPhi) =
        -R * (x.template segment<3>(kNavBiasP) + w.template segment<3>(kNavNoiseGyro));
    xd.template segment<3>(kNavBiasP) = w.template segment<3>(kNavNoiseGyroWalk);
    return xd;
  }
  StateVector derivative(const StateVector& x, const InputVector& u, const NoiseVector& w) const {
    return derivative<double>(x, u, w);
  }
  void jacobians(const StateVector& x, const InputVector& /*u*/, StateMatrix& F, NoiseMatrix& G) const {
    const Eigen::Vector3d dtheta = x.segment<3>(kNavPhi);
    const Eigen::Matrix3d E = rotation_from_vector<double>(dtheta);
    const Eigen::Matrix3d ER = E * R_nominal_;
    // d(Exp(dtheta) a)/d dtheta = -[(Exp(dtheta) a) x] J_l(dtheta) (so3.hpp: Exp(dtheta + e) =
    // Exp(J_l e) Exp(dtheta)), a = R (f - dlambda_A) the nominal specific force in the earth frame.
    const Eigen::Vector3d a = ER * (force_body_ - x.segment<3>(kNavBiasAx));
    F.setZero();
    F.block<3, 3>(kNavX, kNavU).setIdentity();
    F.block<3, 3>(kNavU, kNavBiasAx) = -ER;
    F.block<3, 3>(kNavU, kNavPhi) = -math::skew(a) * left_jacobian<double>(dtheta);
    F.block<3, 3>(kNavPhi, kNavBiasP) = -R_nominal_;
    G.setZero();
    G.block<3, 3>(kNavU, kNavNoiseAcc) = -ER;
    G.block<3, 3>(kNavPhi, kNavNoiseGyro) = -R_nominal_;
    G.block<3, 3>(kNavBiasAx, kNavNoiseAccWalk).setIdentity();
    G.block<3, 3>(kNavBiasP, kNavNoiseGyroWalk).setIdentity();
  }
  NoiseVector noise_psd() const { return psd_; }
  void set_noise_psd(const NoiseVector& psd) { psd_ = psd; }
  /// The error state has no angles to wrap.
  void normalise(StateVector& /*x*/) const {}

 private:
  NoiseVector psd_;
  Eigen::Matrix3d R_nominal_;
  Eigen::Vector3d force_body_;
};

static_assert(ProcessModel<NavMekfModel>);

}  // namespace quadnav::estimation
