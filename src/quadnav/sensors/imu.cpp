#include "quadnav/sensors/imu.hpp"

#include <cmath>

namespace quadnav::sensors {

BiasedTriad::BiasedTriad(double rate_hz, std::uint64_t phase_us,
                         const Eigen::Vector3d& initial_bias, const Eigen::Vector3d& noise_sigma,
                         const Eigen::Vector3d& bias_walk_sigma, BiasWalkModel walk_model)
    : schedule_(rate_hz, phase_us),
      bias_(initial_bias),
      noise_sigma_(noise_sigma),
      bias_walk_sigma_(bias_walk_sigma),
      walk_model_(walk_model) {}

std::optional<Eigen::Vector3d> BiasedTriad::sample(std::uint64_t time_us,
                                                   const Eigen::Vector3d& truth, Generator& gen) {
  if (!schedule_.poll(time_us)) return std::nullopt;
  if (last_sample_us_) {
    const double dt_s = static_cast<double>(time_us - *last_sample_us_) * 1e-6;
    const double step = walk_model_ == BiasWalkModel::kRateDensity ? std::sqrt(dt_s) : dt_s;
    for (int i = 0; i < 3; ++i) bias_(i) += bias_walk_sigma_(i) * step * math::standard_normal(gen);  // (5-3)
  }
  last_sample_us_ = time_us;
  Eigen::Vector3d measured;
  for (int i = 0; i < 3; ++i) measured(i) = truth(i) + bias_(i) + noise_sigma_(i) * math::standard_normal(gen);  // (5-2), (5-5)
  return measured;
}

GyroModel::GyroModel(const GyroConfig& c)
    : triad_(c.rate_hz, c.phase_us, c.initial_bias_rad_s, c.noise_sigma_rad_s, c.bias_walk_sigma,
             c.walk_model) {}

AccelModel::AccelModel(const AccelConfig& c)
    : triad_(c.rate_hz, c.phase_us, c.initial_bias_m_s2, c.noise_sigma_m_s2, c.bias_walk_sigma,
             c.walk_model) {}

}  // namespace quadnav::sensors
