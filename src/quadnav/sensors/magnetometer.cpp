#include "quadnav/sensors/magnetometer.hpp"

namespace quadnav::sensors {

MagnetometerModel::MagnetometerModel(const MagConfig& config, const math::Room& room)
    : schedule_(config.rate_hz, config.phase_us),
      reference_ned_(math::magnetic_reference_ned(room, config.inclination_rad, config.declination_rad)),
      noise_sigma_(config.noise_sigma),
      normalise_(config.normalise) {}

std::optional<Eigen::Vector3d> MagnetometerModel::sample(std::uint64_t time_us,
                                                         const Eigen::Matrix3d& R_ned_body,
                                                         Generator& gen) {
  if (!schedule_.poll(time_us)) return std::nullopt;
  Eigen::Vector3d m = R_ned_body.transpose() * reference_ned_;                    // (5-6)
  for (int i = 0; i < 3; ++i) m(i) += noise_sigma_(i) * math::standard_normal(gen);   // (5-8)
  const double norm = m.norm();
  if (normalise_ && norm > 0.0) m /= norm;
  return m;
}

}  // namespace quadnav::sensors
