#include "quadnav/control/velocity_observer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/math/rotation.hpp"

namespace quadnav::control {

void validate(const VelocityObserverParams& params, const char* name) {
  const std::string prefix = std::string(name) + ".";
  if (!(std::isfinite(params.bandwidth_rad_s) && params.bandwidth_rad_s >= 0.0)) {
    throw std::invalid_argument(prefix + "bandwidth_rad_s: must be finite and >= 0");
  }
}

Eigen::Vector3d velocity_observer_gains(double bandwidth_rad_s, double dt_s) {
  const double z = std::exp(-bandwidth_rad_s * dt_s);
  const double b = 1.0 - z;
  return {1.0 - z * z * z, 1.5 * b * b * (1.0 + z) / dt_s, b * b * b / (dt_s * dt_s)};
}

namespace {
const VelocityObserverParams& validated(const VelocityObserverParams& p) {
  validate(p);
  return p;
}
}  // namespace

VelocityObserver::VelocityObserver(const VelocityObserverParams& params, double mass_kg, double gravity_m_s2)
    : params_(validated(params)), mass_kg_(mass_kg), gravity_m_s2_(gravity_m_s2) {}

const Eigen::Vector3d& VelocityObserver::update(const Eigen::Vector3d& position_ned_m,
                                                const Eigen::Vector3d& velocity_ned_m_s, double dt_s) {
  if (!started_) {
    p_ = position_ned_m;
    v_ = velocity_ned_m_s;
    d_.setZero();
    started_ = true;
    return v_;
  }
  // Predict with the thrust set at the last tick, (3-31): along -z body, plus gravity.
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // no command yet: nothing known to move the vehicle
  if (have_thrust_) {
    a = -(thrust_N_ / mass_kg_) * thrust_axis_;
    a(2) += gravity_m_s2_;
  }
  const Eigen::Vector3d acc = a + d_;
  p_ += v_ * dt_s + acc * (0.5 * dt_s * dt_s);
  v_ += acc * dt_s;
  // Correct with the measured position.
  const Eigen::Vector3d l = velocity_observer_gains(params_.bandwidth_rad_s, dt_s);
  const Eigen::Vector3d r = position_ned_m - p_;
  p_ += l(0) * r;
  v_ += l(1) * r;
  d_ += l(2) * r;
  return v_;
}

void VelocityObserver::set_thrust(double thrust_N, const Eigen::Vector3d& euler_rad) {
  thrust_N_ = thrust_N;
  have_thrust_ = true;
  thrust_axis_ = math::dcm_from_euler(euler_rad).col(2);  // (3-5): body z in NED
}

void VelocityObserver::reset() {
  started_ = false;
  have_thrust_ = false;
  p_.setZero();
  v_.setZero();
  d_.setZero();
  thrust_N_ = 0.0;
  thrust_axis_ = Eigen::Vector3d(0, 0, 1);
}

}  // namespace quadnav::control
