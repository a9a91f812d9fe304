#include "quadnav/estimation/ahrs_model.hpp"

#include <cmath>
#include <numbers>

#include "quadnav/estimation/attitude_jacobians.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

AhrsModel::StateVector AhrsModel::derivative(const StateVector& x, const InputVector& gyro_rad_s,
                                             const NoiseVector& w) const {
  return derivative<double>(x, gyro_rad_s, w);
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
