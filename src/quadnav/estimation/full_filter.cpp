#include "quadnav/estimation/full_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/measurements/mag.hpp"

namespace quadnav::estimation {

Eigen::Vector3d FullSetup::reference_ned() const {
  return unit_reference_field(mag_reference_ned, room, mag_inclination_rad, mag_declination_rad, "FullSetup");
}

NavModel::NoiseVector FullTuning::noise_psd() const {
  if (!(q_sample_period_s > 0.0)) throw std::invalid_argument("FullTuning: q_sample_period_s <= 0");
  NavModel::NoiseVector q;
  q << gyro_noise_var, gyro_bias_walk_var, acc_noise_var, acc_bias_walk_var;  // (6-32) order
  if (!(q.array() >= 0.0).all() || !q.allFinite()) {
    throw std::invalid_argument("FullTuning: Q entries must be finite and >= 0");
  }
  return q * q_sample_period_s;
}

FullFilter::FullFilter(const FullSetup& setup, const FullTuning& tuning)
    : setup_(setup), tuning_(tuning), m_ned_(setup.reference_ned()),
      ekf_(NavModel(tuning.noise_psd(), setup.gravity_m_s2), tuning.ekf) {
  ekf_.set_gate(kFullMag, tuning.mag_gate);
  for (int s = 0; s < 6; ++s) ekf_.set_gate(ir_kind(s), tuning.ir_gates[static_cast<std::size_t>(s)]);
}

void FullFilter::initialise(std::uint64_t time_us, const State& x, const Covariance& P) {
  ekf_.reset(x, P);
  last_time_us_ = time_us;
}

void FullFilter::initialise_from_samples(std::uint64_t time_us, const Eigen::Vector3d& acc_m_s2,
                                         const Eigen::Vector3d& mag_body, const Ranges& ranges_m,
                                         int n_samples) {
  if (n_samples < 1) throw std::invalid_argument("FullFilter: n_samples must be >= 1");
  const Eigen::Vector2d rp = roll_pitch_from_accel(acc_m_s2);
  const double psi = yaw_from_mag(mag_body, rp(0), rp(1), m_ned_);
  const Eigen::Vector3d euler(rp(0), rp(1), psi);
  std::array<int, 3> counts{};
  const Eigen::Vector3d p =
      position_from_ranges(setup_.room, euler, ranges_m, setup_.ir_offsets_body_m, counts);
  State x = State::Zero();
  x.segment<3>(kNavX) = p;
  x.segment<3>(kNavPhi) = euler;

  const double n = n_samples;
  const double g = setup_.gravity_m_s2;
  const double sigma_rp = std::sqrt(tuning_.acc_noise_var.maxCoeff() / n +
                                    tuning_.initial_sigma_acc_bias_m_s2 *
                                        tuning_.initial_sigma_acc_bias_m_s2) / g;
  const double horizontal = std::hypot(m_ned_.x(), m_ned_.y());
  const double tan_incl = std::abs(m_ned_.z()) / horizontal;
  const double sigma_yaw = std::hypot(std::sqrt(tuning_.mag_var.maxCoeff() / n) / horizontal,
                                      sigma_rp * tan_incl) + tuning_.initial_sigma_min_yaw_rad;
  Covariance P = Covariance::Zero();
  const double room_size[3] = {setup_.room.x_room_m, setup_.room.y_room_m, setup_.room.z_room_m};
  for (int k = 0; k < 3; ++k) {
    const int c = counts[static_cast<std::size_t>(k)];
    // With ranges: their noise averaged over samples and sensors, plus the attitude error times
    // the distance (lever of the tilted ray); without: uniform over the room, size / sqrt(12).
    const double var_ir = tuning_.ir_var_m2[static_cast<std::size_t>(2 * k)];
    const double sigma =
        c > 0 ? std::sqrt(var_ir / (n * c)) + sigma_rp * room_size[k] * 0.5 +
                    tuning_.initial_sigma_min_position_m
              : room_size[k] / std::sqrt(12.0);
    P(kNavX + k, kNavX + k) = sigma * sigma;
  }
  for (int i = kNavU; i <= kNavW; ++i) {
    P(i, i) = tuning_.initial_sigma_velocity_m_s * tuning_.initial_sigma_velocity_m_s;
  }
  for (int i = kNavBiasAx; i <= kNavBiasAz; ++i) {
    P(i, i) = tuning_.initial_sigma_acc_bias_m_s2 * tuning_.initial_sigma_acc_bias_m_s2;
  }
  P(kNavPhi, kNavPhi) = sigma_rp * sigma_rp;
  P(kNavTheta, kNavTheta) = sigma_rp * sigma_rp;
  P(kNavPsi, kNavPsi) = sigma_yaw * sigma_yaw;
  for (int i = kNavBiasP; i <= kNavBiasR; ++i) {
    P(i, i) = tuning_.initial_sigma_gyro_bias_rad_s * tuning_.initial_sigma_gyro_bias_rad_s;
  }
  initialise(time_us, x, P);
}

void FullFilter::predict(std::uint64_t time_us, const Eigen::Vector3d& gyro_rad_s,
                         const Eigen::Vector3d& acc_m_s2) {
  if (!last_time_us_) throw std::logic_error("FullFilter::predict before initialise");
  if (time_us < *last_time_us_) {
    throw std::invalid_argument("FullFilter::predict: time went backwards (" +
                                std::to_string(time_us) + " us < " +
                                std::to_string(*last_time_us_) + " us)");
  }
  if (time_us == *last_time_us_) return;
  const double dt = static_cast<double>(time_us - *last_time_us_) * 1e-6;
  NavModel::InputVector u;
  u << gyro_rad_s, acc_m_s2;  // (6-31)
  ekf_.predict(u, dt);
  last_time_us_ = time_us;
}

UpdateResult FullFilter::update_mag(const Eigen::Vector3d& mag_body) {
  const MagMeasurement<15, kNavPhi> meas(m_ned_, tuning_.mag_var, kFullMag);
  const double n = mag_body.norm();
  const Eigen::Vector3d z = n > 0.0 ? Eigen::Vector3d(mag_body / n)
                                    : Eigen::Vector3d::Constant(std::nan(""));
  return ekf_.update(meas, z);
}

IrRangeMeasurement<15, kNavX, kNavPhi> FullFilter::ir_measurement(int sensor_index) const {
  if (sensor_index < 0 || sensor_index >= 6) {
    throw std::out_of_range("IR sensor index must be 0..5 (X1, X2, Y1, Y2, Z1, Z2), got " +
                            std::to_string(sensor_index));
  }
  const auto s = static_cast<std::size_t>(sensor_index);
  return {setup_.room, static_cast<math::IrSensor>(sensor_index), setup_.ir_offsets_body_m[s],
          tuning_.ir_form, tuning_.ir_var_m2[s], ir_kind(sensor_index)};
}

UpdateResult FullFilter::update_ir(int sensor_index, double range_m) {
  const auto meas = ir_measurement(sensor_index);
  return ekf_.update(meas, Eigen::Matrix<double, 1, 1>(range_m));
}

}  // namespace quadnav::estimation
