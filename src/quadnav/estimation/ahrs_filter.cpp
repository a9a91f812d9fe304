#include "quadnav/estimation/ahrs_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/mag.hpp"

namespace quadnav::estimation {

Eigen::Vector3d AhrsSetup::reference_ned() const {
  return unit_reference_field(mag_reference_ned, room, mag_inclination_rad, mag_declination_rad, "AhrsSetup");
}

AhrsModel::NoiseVector AhrsTuning::noise_psd() const {
  if (!(q_sample_period_s > 0.0)) throw std::invalid_argument("AhrsTuning: q_sample_period_s <= 0");
  AhrsModel::NoiseVector q;
  q << gyro_noise_var, gyro_bias_walk_var;  // (6-25) order
  if (!(q.array() >= 0.0).all() || !q.allFinite()) {
    throw std::invalid_argument("AhrsTuning: Q entries must be finite and >= 0");
  }
  return q * q_sample_period_s;
}

AhrsFilter::AhrsFilter(const AhrsSetup& setup, const AhrsTuning& tuning)
    : setup_(setup), tuning_(tuning), m_ned_(setup.reference_ned()),
      ekf_(AhrsModel(tuning.noise_psd()), tuning.ekf) {
  ekf_.set_gate(kAhrsAccel, tuning.accel_gate);
  ekf_.set_gate(kAhrsMag, tuning.mag_gate);
}

void AhrsFilter::initialise(std::uint64_t time_us, const State& x, const Covariance& P) {
  ekf_.reset(x, P);
  last_time_us_ = time_us;
}

void AhrsFilter::initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                                         const Eigen::Vector3d& mag_body, int n_samples) {
  if (n_samples < 1) throw std::invalid_argument("AhrsFilter: n_samples must be >= 1");
  const Eigen::Vector2d rp = roll_pitch_from_accel(acc_m_s2);
  const double psi = yaw_from_mag(mag_body, rp(0), rp(1), m_ned_);
  State x = State::Zero();
  x(kAhrsPhi) = rp(0);
  x(kAhrsTheta) = rp(1);
  x(kAhrsPsi) = psi;
  const double n = n_samples;
  const double g = setup_.gravity_m_s2;
  // Roll/pitch: averaged acc noise plus an unknown acc bias, over g.
  const double sigma_rp = std::sqrt(tuning_.acc_var.maxCoeff() / n +
                                    tuning_.initial_sigma_acc_bias_m_s2 *
                                        tuning_.initial_sigma_acc_bias_m_s2) / g;
  // Yaw: the horizontal field's noise plus the roll/pitch error leaking through the inclination.
  const double horizontal = std::hypot(m_ned_.x(), m_ned_.y());
  const double tan_incl = std::abs(m_ned_.z()) / horizontal;
  const double sigma_yaw = std::hypot(std::sqrt(tuning_.mag_var.maxCoeff() / n) / horizontal,
                                      sigma_rp * tan_incl) + tuning_.initial_sigma_min_yaw_rad;
  Covariance P = Covariance::Zero();
  P(kAhrsPhi, kAhrsPhi) = sigma_rp * sigma_rp;
  P(kAhrsTheta, kAhrsTheta) = sigma_rp * sigma_rp;
  P(kAhrsPsi, kAhrsPsi) = sigma_yaw * sigma_yaw;
  for (int i = kAhrsBiasP; i <= kAhrsBiasR; ++i) {
    P(i, i) = tuning_.initial_sigma_gyro_bias_rad_s * tuning_.initial_sigma_gyro_bias_rad_s;
  }
  initialise(time_us, x, P);
}

void AhrsFilter::predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s) {
  if (!last_time_us_) throw std::logic_error("AhrsFilter::predict before initialise");
  if (time_us < *last_time_us_) {
    throw std::invalid_argument("AhrsFilter::predict: time went backwards (" +
                                std::to_string(time_us) + " us < " +
                                std::to_string(*last_time_us_) + " us)");
  }
  if (time_us == *last_time_us_) return;
  const double dt = static_cast<double>(time_us - *last_time_us_) * 1e-6;
  ekf_.predict(gyro_rad_s, dt);
  last_time_us_ = time_us;
}

UpdateResult AhrsFilter::update_accel(const Eigen::Vector3d& acc_m_s2) {
  const StaticAccelMeasurement<6, kAhrsPhi> meas(setup_.gravity_m_s2, tuning_.acc_var, kAhrsAccel);
  return ekf_.update(meas, acc_m_s2);
}

UpdateResult AhrsFilter::update_mag(const Eigen::Vector3d& mag_body) {
  const MagMeasurement<6, kAhrsPhi> meas(m_ned_, tuning_.mag_var, kAhrsMag);
  const double n = mag_body.norm();
  // A zero or non-finite sample is counted as invalid by the engine.
  const Eigen::Vector3d z = n > 0.0 ? Eigen::Vector3d(mag_body / n)
                                    : Eigen::Vector3d::Constant(std::nan(""));
  return ekf_.update(meas, z);
}

}  // namespace quadnav::estimation
