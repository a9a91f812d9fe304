#include "quadnav/estimation/ahrs_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/constrained_update.hpp"
#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/error_state_accel.hpp"
#include "quadnav/estimation/measurements/error_state_heading.hpp"
#include "quadnav/estimation/measurements/gyro_rest.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/measurements/mag_heading.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/time.hpp"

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
  ekf_.set_gate(kAhrsRest, tuning.rest_gate);
  reference_heading_rad_ = std::atan2(m_ned_.y(), m_ned_.x());
  reference_dip_rad_ = std::atan2(m_ned_.z(), std::hypot(m_ned_.x(), m_ned_.y()));
  const AccelMotionConfig& am = tuning.accel_motion;
  if (!(am.norm_gain >= 0.0) || !(am.rate_gain_m_s2_per_rad_s >= 0.0) || !(am.reject_norm_m_s2 > 0.0) ||
      !std::isfinite(am.norm_gain) || !std::isfinite(am.rate_gain_m_s2_per_rad_s)) {
    throw std::invalid_argument("AhrsTuning.accel_motion: gains must be finite and >= 0, reject_norm_m_s2 > 0");
  }
  const MagDisturbanceConfig& md = tuning.mag_disturbance;
  if (!(md.heading_var_rad2 > 0.0) || !std::isfinite(md.heading_var_rad2) || !(md.norm_tolerance > 0.0) ||
      !(md.dip_tolerance_rad > 0.0) || !(md.recovery_s >= 0.0) || !std::isfinite(md.recovery_s)) {
    throw std::invalid_argument("AhrsTuning.mag_disturbance: heading_var_rad2, norm_tolerance and "
                                "dip_tolerance_rad must be > 0, recovery_s finite and >= 0");
  }
  if (md.norm_tolerance < std::numeric_limits<double>::infinity() &&
      !(setup.mag_reference_norm && *setup.mag_reference_norm > 0.0 && std::isfinite(*setup.mag_reference_norm))) {
    throw std::invalid_argument("AhrsFilter: the magnetometer norm check needs a finite, positive "
                                "AhrsSetup.mag_reference_norm");
  }
  if (!(tuning.gyro_scale_sigma >= 0.0) || !std::isfinite(tuning.gyro_scale_sigma)) {
    throw std::invalid_argument("AhrsTuning: gyro_scale_sigma must be finite and >= 0");
  }
  if (tuning.formulation == AhrsFormulation::kMekf) {
    if (!md.heading_only) {
      throw std::invalid_argument("AhrsTuning: formulation mekf needs mag_disturbance.heading_only (the 3-D "
                                  "magnetometer is the Euler filter's)");
    }
    if (!(tuning.accel_lowpass_tau_s >= 0.0) || !std::isfinite(tuning.accel_lowpass_tau_s)) {
      throw std::invalid_argument("AhrsTuning: accel_lowpass_tau_s must be finite and >= 0");
    }
    if (tuning.accel_lowpass_tau_s > 0.0) gravity_lowpass_.emplace(tuning.accel_lowpass_tau_s);
    mekf_.emplace(MekfModel(tuning.noise_psd()), tuning.ekf);
    mekf_->set_gate(kAhrsAccel, tuning.accel_gate);
    mekf_->set_gate(kAhrsMag, tuning.mag_gate);
    mekf_->set_gate(kAhrsRest, tuning.rest_gate);
  } else if (tuning.gyro_scale_sigma > 0.0 || tuning.accel_lowpass_tau_s != 0.0) {
    throw std::invalid_argument("AhrsTuning: gyro_scale_sigma and accel_lowpass_tau_s are options of formulation mekf");
  }
  const RestDetectionConfig& rc = tuning.rest;
  if (!(rc.gyro_threshold_rad_s > 0.0) || !(rc.acc_threshold_m_s2 > 0.0) || !(rc.min_duration_s >= 0.0) ||
      !std::isfinite(rc.min_duration_s) || !(rc.rate_var.array() > 0.0).all() || !rc.rate_var.allFinite()) {
    throw std::invalid_argument("AhrsTuning.rest: thresholds and rate_var must be > 0, min_duration_s >= 0");
  }
}

void AhrsFilter::initialise(std::uint64_t time_us, const State& x, const Covariance& P) {
  if (mekf_) {
    detail::check_reset(x, P, "AhrsFilter");
    q_nominal_ = math::quat_from_euler(Eigen::Vector3d(x.segment<3>(kAhrsPhi)));
    q_gyro_ = q_nominal_;
    bias_nominal_ = x.segment<3>(kAhrsBiasP);
    Covariance T = Covariance::Identity();
    T.block<3, 3>(kMekfAttitude, kMekfAttitude) = rotation_error_from_euler_error(x.segment<3>(kAhrsPhi));
    mekf_->reset(MekfModel::StateVector::Zero(), T * P * T.transpose());
    refresh_euler_view();
  } else {
    ekf_.reset(x, P);
  }
  last_time_us_ = time_us;
}

void AhrsFilter::refresh_euler_view() {
  const Eigen::Vector3d euler = math::euler_from_quat(q_nominal_);
  euler_state_ << euler, bias_nominal_;
  // d eta = E(phi, theta) R^T d theta (so3.hpp).
  Covariance T = Covariance::Identity();
  T.block<3, 3>(kAhrsPhi, kAhrsPhi) = euler_error_from_rotation_error(euler, q_nominal_.toRotationMatrix());
  euler_covariance_ = T * mekf_->covariance() * T.transpose();
  math::symmetrise(euler_covariance_);
}

void AhrsFilter::inject_error() {
  const MekfModel::StateVector& dx = mekf_->state();
  // R <- Exp(dtheta) R (mekf_model.hpp). P is kept: the reset Jacobian I - [dtheta / 2 x] differs
  // from I by half of one update's correction, a second-order term in the error.
  q_nominal_ = (quaternion_from_vector(dx.segment<3>(kMekfAttitude)) * q_nominal_).normalized();
  bias_nominal_ += dx.segment<3>(kMekfBias);
  mekf_->reset(MekfModel::StateVector::Zero(), mekf_->covariance());
  refresh_euler_view();
}

Eigen::Vector3d GravityLowPass::step(const Eigen::Vector3d& a, double dt_s) {
  if (dt_s > 0.0 && dt_s != dt_s_) {
    // Second-order Butterworth by the bilinear transform with prewarping: K = tan(pi f_c dt).
    dt_s_ = dt_s;
    const double fc = std::sqrt(2.0) / (2.0 * std::numbers::pi * tau_s_);
    const double k = std::tan(std::numbers::pi * fc * dt_s);
    const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
    a1_ = 2.0 * (k * k - 1.0) * norm;
    a2_ = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
    // b0 = k^2 norm, written as (1 + a1 + a2) / 4 so that the gain at 0 Hz, (b0 + b1 + b2) /
    // (1 + a1 + a2), is 1 to rounding although the poles are within k ~ 1e-3 of 1.
    b0_ = 0.25 * (1.0 + a1_ + a2_);
    b1_ = 2.0 * b0_;
    b2_ = b0_;
  }
  if (!(dt_s_ > 0.0)) return a;  // no step yet, so no coefficients: the sample itself
  if (!z1_) {
    // At rest on the first sample: the output equals it.
    z1_ = Eigen::Vector3d(a * (1.0 - b0_));
    z2_ = Eigen::Vector3d(a * (b2_ - a2_));
  }
  const Eigen::Vector3d y = b0_ * a + *z1_;
  *z1_ = b1_ * a - a1_ * y + *z2_;
  *z2_ = b2_ * a - a2_ * y;
  return y;
}

Eigen::Quaterniond AhrsFilter::attitude() const {
  return mekf_ ? q_nominal_ : math::quat_from_euler(Eigen::Vector3d(ekf_.state().segment<3>(kAhrsPhi)));
}

Eigen::Matrix3d AhrsFilter::attitude_error_covariance() const {
  if (mekf_) return mekf_->covariance().block<3, 3>(kMekfAttitude, kMekfAttitude);
  const Eigen::Matrix3d T = rotation_error_from_euler_error(ekf_.state().segment<3>(kAhrsPhi));
  return T * ekf_.covariance().block<3, 3>(kAhrsPhi, kAhrsPhi) * T.transpose();
}

void AhrsFilter::initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                                         const Eigen::Vector3d& mag_body, int n_samples,
                                         const std::optional<Eigen::Vector3d>& gyro_bias_rad_s) {
  if (n_samples < 1) throw std::invalid_argument("AhrsFilter: n_samples must be >= 1");
  const Eigen::Vector2d rp = roll_pitch_from_accel(acc_m_s2);
  const double psi = yaw_from_mag(mag_body, rp(0), rp(1), m_ned_);
  State x = State::Zero();
  x(kAhrsPhi) = rp(0);
  x(kAhrsTheta) = rp(1);
  x(kAhrsPsi) = psi;
  if (gyro_bias_rad_s) {
    if (!gyro_bias_rad_s->allFinite()) throw std::invalid_argument("AhrsFilter: non-finite initial gyro bias");
    x.segment<3>(kAhrsBiasP) = *gyro_bias_rad_s;
  }
  const double n = n_samples;
  const double g = setup_.gravity_m_s2;
  // Roll/pitch: averaged acc noise plus an unknown acc bias, over g.
  const double sigma_rp = std::sqrt(tuning_.acc_var.maxCoeff() / n +
                                    tuning_.initial_sigma_acc_bias_m_s2 *
                                        tuning_.initial_sigma_acc_bias_m_s2) / g;
  // Yaw: the horizontal field's noise plus the roll/pitch error leaking through the inclination.
  const double sigma_yaw =
      yaw_sigma_from_mag(m_ned_, tuning_.mag_var.maxCoeff() / n, sigma_rp, tuning_.initial_sigma_min_yaw_rad);
  Covariance P = Covariance::Zero();
  P(kAhrsPhi, kAhrsPhi) = sigma_rp * sigma_rp;
  P(kAhrsTheta, kAhrsTheta) = sigma_rp * sigma_rp;
  P(kAhrsPsi, kAhrsPsi) = sigma_yaw * sigma_yaw;
  for (int i = kAhrsBiasP; i <= kAhrsBiasR; ++i) {
    P(i, i) = tuning_.initial_sigma_gyro_bias_rad_s * tuning_.initial_sigma_gyro_bias_rad_s;
  }
  initialise(time_us, x, P);
}

void AhrsFilter::reset_yaw(double psi_rad, double sigma_rad) {
  if (!mekf_) {
    ekf_.reset_entry(kAhrsPsi, psi_rad, sigma_rad, "AhrsFilter::reset_yaw");
    return;
  }
  // A turn about the earth's vertical changes psi by its angle (R = Rz(psi) Ry Rx, (3-5)), and
  // its error is dtheta_z.
  mekf_->reset_entry(kMekfAttitude + 2, 0.0, sigma_rad, "AhrsFilter::reset_yaw");
  const double turn = math::wrap_pi(psi_rad - euler_state_(kAhrsPsi));
  q_nominal_ = (Eigen::Quaterniond(Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ())) * q_nominal_).normalized();
  refresh_euler_view();
}

HeadingReset AhrsFilter::reset_yaw_to_mag(const Eigen::Vector3d& mag_body) {
  const State& x = state();
  const double tilt_sigma = std::sqrt(std::max(covariance()(kAhrsPhi, kAhrsPhi), covariance()(kAhrsTheta, kAhrsTheta)));
  const HeadingReset h = heading_from_mag(mag_body, x.segment<3>(kAhrsPhi), tilt_sigma, m_ned_, tuning_.mag_var.maxCoeff(),
                                          tuning_.initial_sigma_min_yaw_rad);
  reset_yaw(h.psi_rad, h.sigma_rad);
  return h;
}

void AhrsFilter::predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s) {
  if (!last_time_us_) throw std::logic_error("AhrsFilter::predict before initialise");
  if (time_us < *last_time_us_) {
    throw std::invalid_argument("AhrsFilter::predict: time went backwards (" +
                                std::to_string(time_us) + " us < " +
                                std::to_string(*last_time_us_) + " us)");
  }
  if (time_us == *last_time_us_) return;
  const double dt = math::to_seconds(time_us - *last_time_us_);
  if (mekf_) {
    const Eigen::Vector3d rate = gyro_rad_s - bias_nominal_;  // (5-2)
    if (!rate.allFinite()) throw std::invalid_argument("AhrsFilter::predict: non-finite gyro sample");
    // F and G at the step's mid-point attitude; the nominal turns by rate dt about the body axis
    // (exact for the rate held over the step).
    MekfModel& model = mekf_->mutable_model();
    model.set_nominal((q_nominal_ * quaternion_from_vector(0.5 * dt * rate)).toRotationMatrix());
    if (tuning_.gyro_scale_sigma > 0.0) {
      // Scale factor and misalignment: a rate error of gyro_scale_sigma |omega| per sample.
      const double s = tuning_.gyro_scale_sigma * rate.norm();
      MekfModel::NoiseVector q;
      q << (tuning_.gyro_noise_var.array() + s * s).matrix(), tuning_.gyro_bias_walk_var;
      model.set_noise_psd(q * tuning_.q_sample_period_s);
    }
    mekf_->predict(rate, dt);
    const Eigen::Quaterniond turn = quaternion_from_vector(dt * rate);
    q_nominal_ = (q_nominal_ * turn).normalized();
    q_gyro_ = (q_gyro_ * turn).normalized();
    last_dt_s_ = dt;
    refresh_euler_view();
  } else {
    ekf_.predict(gyro_rad_s, dt);
  }
  last_time_us_ = time_us;
  last_gyro_rad_s_ = gyro_rad_s;
}

namespace {

// A sample a real-data check kept from the update (before the gate): no NIS, no innovation.
UpdateResult rejected_by_check(int dof) {
  UpdateResult r;
  r.status = UpdateStatus::kRejected;
  r.dof = dof;
  return r;
}

}  // namespace

UpdateResult AhrsFilter::update_accel(const Eigen::Vector3d& acc_m_s2) {
  const AccelMotionConfig& am = tuning_.accel_motion;
  // kMekf: the same R, on the error state.
  const auto error_state_update = [&](const Eigen::Vector3d& variance) {
    UpdateResult r;
    if (gravity_lowpass_) {
      // The low-passed specific force in the earth frame of the estimate: R (R_gyro^T LP(R_gyro f)),
      // which the static model with R = I predicts, -Exp(dtheta)^T g_ned.
      const Eigen::Vector3d lp = gravity_lowpass_->step(q_gyro_ * acc_m_s2, last_dt_s_);
      // The low-pass mixes the samples of the last ~tau seconds, each turned by the gyro-only
      // attitude, whose scale and misalignment error (gyro_scale_sigma) turns them by about
      // gyro_scale_sigma |omega| tau: that tilt of the averaged vector, g times it, adds to R.
      const double turn = tuning_.gyro_scale_sigma * (last_gyro_rad_s_ - bias_nominal_).norm() * tuning_.accel_lowpass_tau_s;
      const double extra = setup_.gravity_m_s2 * setup_.gravity_m_s2 * turn * turn;
      const ErrorStateAccelMeasurement<6, kMekfAttitude> meas(Eigen::Matrix3d::Identity(), setup_.gravity_m_s2,
                                                              Eigen::Vector3d(variance.array() + extra), kAhrsAccel);
      r = mekf_->update(meas, Eigen::Vector3d(q_nominal_ * (q_gyro_.conjugate() * lp)));
    } else {
      const ErrorStateAccelMeasurement<6, kMekfAttitude> meas(q_nominal_.toRotationMatrix(), setup_.gravity_m_s2,
                                                              variance, kAhrsAccel);
      r = mekf_->update(meas, acc_m_s2);
    }
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  };
  if (!am.enabled) {
    if (mekf_) return error_state_update(tuning_.acc_var);
    const StaticAccelMeasurement<6, kAhrsPhi> meas(setup_.gravity_m_s2, tuning_.acc_var, kAhrsAccel);
    return ekf_.update(meas, acc_m_s2);
  }
  const double deviation = std::abs(acc_m_s2.norm() - setup_.gravity_m_s2);
  if (deviation > am.reject_norm_m_s2) {
    ++counters_.acc_rejected_motion;
    return rejected_by_check(3);
  }
  // Motion-adaptive R (AccelMotionConfig): the lower bound of the unmodelled acceleration and the
  // rate's share, as standard deviations added in quadrature.
  const double rate = (last_gyro_rad_s_ - state().segment<3>(kAhrsBiasP)).norm();
  const double s_norm = am.norm_gain * deviation;
  const double s_rate = am.rate_gain_m_s2_per_rad_s * rate;
  const double extra = s_norm * s_norm + s_rate * s_rate;
  if (extra > tuning_.acc_var.maxCoeff()) ++counters_.acc_downweighted;
  if (mekf_) return error_state_update((tuning_.acc_var.array() + extra).matrix());
  const StaticAccelMeasurement<6, kAhrsPhi> meas(setup_.gravity_m_s2,
                                                 (tuning_.acc_var.array() + extra).matrix(), kAhrsAccel);
  return ekf_.update(meas, acc_m_s2);
}

UpdateResult AhrsFilter::update_mag(const Eigen::Vector3d& mag_body) {
  const MagDisturbanceConfig& md = tuning_.mag_disturbance;
  if (md.active() && mag_body.allFinite() && mag_body.norm() > 0.0) {
    const std::uint64_t now = last_time_us_.value_or(0);
    bool disturbed = false;
    if (md.norm_tolerance < std::numeric_limits<double>::infinity() &&
        std::abs(mag_body.norm() / *setup_.mag_reference_norm - 1.0) > md.norm_tolerance) {
      ++counters_.mag_rejected_norm;
      disturbed = true;
    } else if (md.dip_tolerance_rad < std::numeric_limits<double>::infinity()) {
      const LevelledField l(mag_body, state()(kAhrsPhi), state()(kAhrsTheta));
      if (std::abs(l.dip() - reference_dip_rad_) > md.dip_tolerance_rad) {
        ++counters_.mag_rejected_dip;
        disturbed = true;
      }
    }
    if (disturbed) {
      mag_disturbed_us_ = now;
      return rejected_by_check(md.heading_only ? 1 : 3);
    }
    if (mag_disturbed_us_ && math::to_seconds(now - *mag_disturbed_us_) < md.recovery_s) {
      ++counters_.mag_rejected_recovery;
      return rejected_by_check(md.heading_only ? 1 : 3);
    }
  }
  // A zero or non-finite sample is counted as invalid by either update.
  if (md.heading_only) return update_heading(mag_body);
  const MagMeasurement<6, kAhrsPhi> meas(m_ned_, tuning_.mag_var, kAhrsMag);
  const double n = mag_body.norm();
  const Eigen::Vector3d z = n > 0.0 ? Eigen::Vector3d(mag_body / n)
                                    : Eigen::Vector3d::Constant(std::nan(""));
  return ekf_.update(meas, z);
}

UpdateResult AhrsFilter::update_heading(const Eigen::Vector3d& mag_body) {
  const double var = tuning_.mag_disturbance.heading_var_rad2;
  if (mekf_) {
    const ErrorStateHeadingMeasurement<6, kMekfAttitude> meas(mag_body, q_nominal_.toRotationMatrix(), m_ned_, var,
                                                              kAhrsMag);
    const UpdateResult r = heading_update(*mekf_, meas);
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  }
  const MagHeadingMeasurement<6, kAhrsPhi> meas(mag_body, reference_heading_rad_, var, kAhrsMag, true);
  return heading_update(ekf_, meas);
}

template <class EngineT, class Meas>
UpdateResult AhrsFilter::heading_update(EngineT& engine, const Meas& meas) {
  // The engine's scalar update with the tilt rows of the gain (roll/pitch, or dtheta_x,y; both
  // states 0 and 1) held at zero (constrained_update.hpp).
  static_assert(kAhrsPhi == 0 && kAhrsTheta == 1 && kMekfAttitude == 0, "tilt rows of both state layouts");
  return update_holding_two_states(engine, meas, heading_stats_, kAhrsMag, 0);
}

std::optional<UpdateResult> AhrsFilter::update_rest(const Eigen::Vector3d& gyro_rad_s,
                                                    const Eigen::Vector3d& acc_m_s2) {
  const RestDetectionConfig& rc = tuning_.rest;
  if (!rc.enabled || !last_time_us_) return std::nullopt;
  const bool still = gyro_rad_s.allFinite() && acc_m_s2.allFinite() &&
                     gyro_rad_s.norm() < rc.gyro_threshold_rad_s &&
                     std::abs(acc_m_s2.norm() - setup_.gravity_m_s2) < rc.acc_threshold_m_s2;
  if (!still) {
    rest_since_us_.reset();
    return std::nullopt;
  }
  if (!rest_since_us_) rest_since_us_ = *last_time_us_;
  if (math::to_seconds(*last_time_us_ - *rest_since_us_) < rc.min_duration_s) return std::nullopt;
  ++counters_.rest_samples;
  if (mekf_) {
    // The error state holds the bias error: z = gyro - lambda_nominal measures it.
    const GyroRestMeasurement<6, kMekfBias> meas(rc.rate_var, kAhrsRest);
    const UpdateResult r = mekf_->update(meas, Eigen::Vector3d(gyro_rad_s - bias_nominal_));
    if (r.status == UpdateStatus::kAccepted) inject_error();
    return r;
  }
  const GyroRestMeasurement<6, kAhrsBiasP> meas(rc.rate_var, kAhrsRest);
  return ekf_.update(meas, gyro_rad_s);
}

}  // namespace quadnav::estimation
