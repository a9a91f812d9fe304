#include "quadnav/estimation/ahrs_model.hpp"

#include <cmath>
#include <numbers>

#include "quadnav/estimation/attitude_jacobians.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

AhrsModel::StateVector AhrsModel::derivative(const StateVector& x, const InputVector& gyro_rad_s,
                                             const NoiseVector& w) const {
  const Eigen::Vector3d rate = gyro_rad_s - x.segment<3>(kAhrsBiasP) - w.segment<3>(kAhrsNoiseGyro);
  StateVector xd;
  xd.segment<3>(kAhrsPhi) = math::euler_rate_matrix(x(kAhrsPhi), x(kAhrsTheta)) * rate;  // (6-23a..c)
  xd.segment<3>(kAhrsBiasP) = w.segment<3>(kAhrsNoiseGyroWalk);                        // (6-23d..f)
  return xd;
}

void AhrsModel::jacobians(const StateVector& x, const InputVector& gyro_rad_s, StateMatrix& F,
                          NoiseMatrix& G) const {
  const double phi = x(kAhrsPhi), theta = x(kAhrsTheta);
  const Eigen::Vector3d rate = gyro_rad_s - x.segment<3>(kAhrsBiasP);
  const Eigen::Matrix3d E = math::euler_rate_matrix(phi, theta);
  F.setZero();
  F.block<3, 3>(kAhrsPhi, kAhrsPhi) = euler_rate_jacobian(phi, theta, rate);
  F.block<3, 3>(kAhrsPhi, kAhrsBiasP) = -E;
  G.setZero();
  G.block<3, 3>(kAhrsPhi, kAhrsNoiseGyro) = -E;
  G.block<3, 3>(kAhrsBiasP, kAhrsNoiseGyroWalk).setIdentity();
}

void AhrsModel::normalise(StateVector& x) const {
  // fmod only when needed: this runs after every update.
  if (!(std::abs(x(kAhrsPhi)) < std::numbers::pi)) x(kAhrsPhi) = math::wrap_pi(x(kAhrsPhi));
  if (!(std::abs(x(kAhrsPsi)) < std::numbers::pi)) x(kAhrsPsi) = math::wrap_pi(x(kAhrsPsi));
}

}  // namespace quadnav::estimation
