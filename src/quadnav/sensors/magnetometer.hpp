#pragma once
// Three-axis magnetometer (5-6...5-8): the body components of the room-frame reference field,
// plus white noise, normalised to unit length each sample as the thesis does (5-3-3).

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/sensors/schedule.hpp"

namespace quadnav::sensors {

struct MagConfig {
  bool enabled{true};
  double rate_hz{100.0};      // 7-3-5: the MicroMag3 is read within the 100 Hz loop
  std::uint64_t phase_us{0};
  // App. A-2 prints declination 60 deg and inclination 0 deg; figure 5-3's text gives ~60 deg
  // inclination (down) and ~0-2 deg declination for the Netherlands: the printed pair looks
  // swapped. The printed values are the simulation default (docs/sensors.md).
  double inclination_rad{math::deg_to_rad(0.0)};   // App. A-2; positive = field points down
  double declination_rad{math::deg_to_rad(60.0)};  // App. A-2; positive = magnetic north east of true north
  Eigen::Vector3d noise_sigma{0.0056, 0.0068, 0.0024};  // App. A-2 [-], in units of the field magnitude
  bool normalise{true};                                 // 5-3-3: each sample normalised
};

class MagnetometerModel {
 public:
  /// The room supplies psi_room (the heading of its x axis).
  MagnetometerModel(const MagConfig& config, const math::Room& room);

  /// If due: m = R^T m_ned + noise (5-6, 5-8), then m / |m| when normalising. Draws 3 normals.
  std::optional<Eigen::Vector3d> sample(std::uint64_t time_us, const Eigen::Matrix3d& R_ned_body,
                                        Generator& gen);

  /// The unit reference field in the room frame, m_ned (math::magnetic_reference_ned).
  const Eigen::Vector3d& reference_ned() const { return reference_ned_; }
  const RateScheduler& schedule() const { return schedule_; }

 private:
  RateScheduler schedule_;
  Eigen::Vector3d reference_ned_;
  Eigen::Vector3d noise_sigma_;
  bool normalise_;
};

}  // namespace quadnav::sensors
