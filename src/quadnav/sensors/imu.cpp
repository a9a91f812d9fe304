#include "quadnav/sensors/imu.hpp"

#include <cmath>

#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::sensors {

BiasedAxis::BiasedAxis(double initial_bias, double noise_sigma, double bias_walk_sigma,
                       BiasWalkModel walk_model)
    : bias_(initial_bias), noise_sigma_(noise_sigma), bias_walk_sigma_(bias_walk_sigma), walk_model_(walk_model) {}

void BiasedAxis::walk(double dt_s, Generator& gen) {
  const double step = walk_model_ == BiasWalkModel::kRateDensity ? std::sqrt(dt_s) : dt_s;
  bias_ += bias_walk_sigma_ * step * math::standard_normal(gen);  // (5-3)
}

double BiasedAxis::read(double truth, Generator& gen) const {
  return truth + bias_ + noise_sigma_ * math::standard_normal(gen);  // (5-2), (5-5)
}

BiasedTriad::BiasedTriad(double rate_hz, std::uint64_t phase_us,
                         const Eigen::Vector3d& initial_bias, const Eigen::Vector3d& noise_sigma,
                         const Eigen::Vector3d& bias_walk_sigma, BiasWalkModel walk_model)
    : schedule_(rate_hz, phase_us),
      axes_{BiasedAxis(initial_bias(0), noise_sigma(0), bias_walk_sigma(0), walk_model),
            BiasedAxis(initial_bias(1), noise_sigma(1), bias_walk_sigma(1), walk_model),
            BiasedAxis(initial_bias(2), noise_sigma(2), bias_walk_sigma(2), walk_model)} {}

std::optional<Eigen::Vector3d> BiasedTriad::sample(std::uint64_t time_us,
                                                   const Eigen::Vector3d& truth, Generator& gen) {
  if (!schedule_.poll(time_us)) return std::nullopt;
  // All three walks before the three readings: the draw order of the documented contract.
  if (last_sample_us_) {
    const double dt_s = math::to_seconds(time_us - *last_sample_us_);
    for (BiasedAxis& axis : axes_) axis.walk(dt_s, gen);
  }
  last_sample_us_ = time_us;
  Eigen::Vector3d measured;
  for (int i = 0; i < 3; ++i) measured(i) = axes_[static_cast<std::size_t>(i)].read(truth(i), gen);
  return measured;
}

GyroModel::GyroModel(const GyroConfig& c)
    : triad_(c.rate_hz, c.phase_us, c.initial_bias_rad_s, c.noise_sigma_rad_s, c.bias_walk_sigma,
             c.walk_model) {}

AccelModel::AccelModel(const AccelConfig& c)
    : triad_(c.rate_hz, c.phase_us, c.initial_bias_m_s2, c.noise_sigma_m_s2, c.bias_walk_sigma,
             c.walk_model) {}

}  // namespace quadnav::sensors
