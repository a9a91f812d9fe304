#include "quadnav/estimation/nav_model.hpp"

#include <cmath>
#include <numbers>

#include "quadnav/estimation/attitude_jacobians.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

NavModel::StateVector NavModel::derivative(const StateVector& x, const InputVector& u,
                                           const NoiseVector& w) const {
  return derivative<double>(x, u, w);
}

void NavModel::jacobians(const StateVector& x, const InputVector& u, StateMatrix& F,
                         NoiseMatrix& G) const {
  const EulerTrig trig(x(kNavPhi), x(kNavTheta), x(kNavPsi));
  const Eigen::Matrix3d R = math::dcm_from_euler(trig);
  const std::array<Eigen::Matrix3d, 3> dR = dcm_partials(trig);
  const Eigen::Vector3d V = x.segment<3>(kNavU);
  const Eigen::Vector3d rate = u.segment<3>(kNavInputGyro) - x.segment<3>(kNavBiasP);
  const Eigen::Matrix3d E = math::euler_rate_matrix(trig);
  const double g = gravity_m_s2_;
  const double cph = trig.cph, sph = trig.sph, cth = trig.cth, sth = trig.sth;

  F.setZero();
  // position rows
  F.block<3, 3>(kNavX, kNavU) = R;
  for (int k = 0; k < 3; ++k) F.block<3, 1>(kNavX, kNavPhi + k) = dR[static_cast<std::size_t>(k)] * V;
  // velocity rows: d(-omega x V)/dV = -[omega x]; d(V x omega)/d lambda_g = -[V x]
  F.block<3, 3>(kNavU, kNavU) = -math::skew(rate);
  F.block<3, 3>(kNavU, kNavBiasAx) = -Eigen::Matrix3d::Identity();
  F.block<3, 1>(kNavU, kNavPhi) = g * Eigen::Vector3d(0.0, cph * cth, -sph * cth);
  F.block<3, 1>(kNavU, kNavTheta) = g * Eigen::Vector3d(-cth, -sph * sth, -cph * sth);
  F.block<3, 3>(kNavU, kNavBiasP) = -math::skew(V);
  // attitude rows
  F.block<3, 3>(kNavPhi, kNavPhi) = euler_rate_jacobian(trig, rate);
  F.block<3, 3>(kNavPhi, kNavBiasP) = -E;

  G.setZero();
  G.block<3, 3>(kNavU, kNavNoiseGyro) = -math::skew(V);
  G.block<3, 3>(kNavU, kNavNoiseAcc) = -Eigen::Matrix3d::Identity();
  G.block<3, 3>(kNavPhi, kNavNoiseGyro) = -E;
  G.block<3, 3>(kNavBiasAx, kNavNoiseAccWalk).setIdentity();
  G.block<3, 3>(kNavBiasP, kNavNoiseGyroWalk).setIdentity();
}

void NavModel::derivative_and_jacobians(const StateVector& x, const InputVector& u,
                                        StateVector& xd, StateMatrix& F, NoiseMatrix& G) const {
  jacobians(x, u, F, G);
  // f(x, u, 0) from the Jacobian blocks already built: p_dot = R V, E omega, R^T g.
  const Eigen::Vector3d V = x.segment<3>(kNavU);
  const Eigen::Vector3d rate = u.segment<3>(kNavInputGyro) - x.segment<3>(kNavBiasP);
  const Eigen::Vector3d force = u.segment<3>(kNavInputAcc) - x.segment<3>(kNavBiasAx);
  const Eigen::Matrix3d minus_E = F.block<3, 3>(kNavPhi, kNavBiasP);
  // R^T g_ned = g R.row(2)^T, and R is the block dp_dot/dV of F.
  const Eigen::Vector3d gravity_body = gravity_m_s2_ * F.block<1, 3>(kNavZ, kNavU).transpose();
  xd.segment<3>(kNavX) = F.block<3, 3>(kNavX, kNavU) * V;                  // (6-30a..c)
  xd.segment<3>(kNavU) = force - rate.cross(V) + gravity_body;            // (6-30d..f)
  xd.segment<3>(kNavBiasAx).setZero();                                    // (6-30g..i)
  xd.segment<3>(kNavPhi) = -minus_E * rate;                               // (6-30j..l)
  xd.segment<3>(kNavBiasP).setZero();                                     // (6-30m..o)
}

void NavModel::normalise(StateVector& x) const {
  // fmod only when needed: this runs after every update.
  if (!(std::abs(x(kNavPhi)) < std::numbers::pi)) x(kNavPhi) = math::wrap_pi(x(kNavPhi));
  if (!(std::abs(x(kNavPsi)) < std::numbers::pi)) x(kNavPsi) = math::wrap_pi(x(kNavPsi));
}

}  // namespace quadnav::estimation
