#include "quadnav/estimation/ahrs_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/accel.hpp"
#include "quadnav/estimation/measurements/gyro_rest.hpp"
#include "quadnav/estimation/measurements/mag.hpp"
#include "quadnav/estimation/measurements/mag_heading.hpp"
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
  const RestDetectionConfig& rc = tuning.rest;
  if (!(rc.gyro_threshold_rad_s > 0.0) || !(rc.acc_threshold_m_s2 > 0.0) || !(rc.min_duration_s >= 0.0) ||
      !std::isfinite(rc.min_duration_s) || !(rc.rate_var.array() > 0.0).all() || !rc.rate_var.allFinite()) {
    throw std::invalid_argument("AhrsTuning.rest: thresholds and rate_var must be > 0, min_duration_s >= 0");
  }
}

void AhrsFilter::initialise(std::uint64_t time_us, const State& x, const Covariance& P) {
  ekf_.reset(x, P);
  last_time_us_ = time_us;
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
  ekf_.reset_entry(kAhrsPsi, psi_rad, sigma_rad, "AhrsFilter::reset_yaw");
}

HeadingReset AhrsFilter::reset_yaw_to_mag(const Eigen::Vector3d& mag_body) {
  const State& x = ekf_.state();
  const double tilt_sigma = std::sqrt(std::max(ekf_.covariance()(kAhrsPhi, kAhrsPhi), ekf_.covariance()(kAhrsTheta, kAhrsTheta)));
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
  ekf_.predict(gyro_rad_s, dt);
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
  if (!am.enabled) {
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
  const double rate = (last_gyro_rad_s_ - ekf_.state().segment<3>(kAhrsBiasP)).norm();
  const double s_norm = am.norm_gain * deviation;
  const double s_rate = am.rate_gain_m_s2_per_rad_s * rate;
  const double extra = s_norm * s_norm + s_rate * s_rate;
  if (extra > tuning_.acc_var.maxCoeff()) ++counters_.acc_downweighted;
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
      const LevelledField l(mag_body, ekf_.state()(kAhrsPhi), ekf_.state()(kAhrsTheta));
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
  // The engine's scalar update with one constraint: the roll/pitch rows of the gain are zero.
  // Rows of K are independent in the trace of the Joseph-form P+, so the other rows keep their
  // optimal value P H^T / S and P+ below is exact for this gain; the tilt variances are unchanged.
  const MagHeadingMeasurement<6, kAhrsPhi> meas(mag_body, reference_heading_rad_,
                                                tuning_.mag_disturbance.heading_var_rad2, kAhrsMag, true);
  MeasurementStats& st = heading_stats_;
  UpdateResult result;
  result.dof = 1;
  Eigen::Matrix<double, 1, 1> h;
  Eigen::Matrix<double, 1, 6> H;
  const State& x = ekf_.state();
  const Covariance& P = ekf_.covariance();
  if (!meas.evaluate(x, h, H) || !std::isfinite(h(0))) {
    ++st.invalid;
    return result;
  }
  const double r = meas.noise_variance()(0);
  const double y = meas.z()(0) - h(0);
  const State pht = P * H.transpose();
  const double s = H.dot(pht) + r;
  const double nis = y * y / s;
  result.nis = nis;
  result.innovation = Eigen::Matrix<double, 1, 1>::Constant(y);
  result.innovation_variance = Eigen::Matrix<double, 1, 1>::Constant(s);
  st.last_innovation = Eigen::Matrix<double, 1, 1>::Constant(y);
  st.last_nis = nis;
  st.last_dof = 1;
  st.nis_sum += nis;
  ++st.nis_count;
  if (ekf_.gate(kAhrsMag).enabled && nis > ekf_.gate_threshold(kAhrsMag, 1)) {
    ++st.rejected;
    result.status = UpdateStatus::kRejected;
    return result;
  }
  State k = pht / s;
  k(kAhrsPhi) = 0.0;
  k(kAhrsTheta) = 0.0;
  Covariance ikh = Covariance::Identity();
  ikh.noalias() -= k * H;
  Covariance P_new = ikh * P * ikh.transpose();
  P_new.noalias() += r * k * k.transpose();
  P_new = 0.5 * (P_new + P_new.transpose());
  ekf_.reset(State(x + k * y), P_new);
  ++st.accepted;
  result.status = UpdateStatus::kAccepted;
  return result;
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
  const GyroRestMeasurement<6, kAhrsBiasP> meas(rc.rate_var, kAhrsRest);
  return ekf_.update(meas, gyro_rad_s);
}

}  // namespace quadnav::estimation
