#pragma once
// Initial state from the first samples: roll and pitch from the accelerometer (gravity only,
// (6-27a..c) inverted), yaw from the tilt-compensated magnetometer, position from the IR ranges
// (each axis from its pair X1/X2, Y1/Y2, Z1/Z2 assuming every sensor sees its own wall, as near
// level and aligned with the room, 5-4-2).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"

namespace quadnav::estimation {

/// The unit reference field both filters use: `override_ned` normalised if set (throws
/// std::invalid_argument naming `who` when it is zero or non-finite), else the physical field of
/// the room's inclination and declination (math::magnetic_reference_ned).
Eigen::Vector3d unit_reference_field(const std::optional<Eigen::Vector3d>& override_ned, const math::Room& room,
                                     double inclination_rad, double declination_rad, const char* who);

/// [phi, theta] from a specific force measured at rest: f = g [sin(theta), -cos(theta) sin(phi),
/// -cos(theta) cos(phi)] (6-27a..c): phi = atan2(-f_y, -f_z), theta = atan2(f_x, |f_yz|).
Eigen::Vector2d roll_pitch_from_accel(const Eigen::Vector3d& acc_m_s2);

/// psi from the body field m_body = R^T m_ned at known roll and pitch: levels m_body with
/// Ry(theta) Rx(phi) and compares its horizontal direction with m_ned's. Needs a horizontal field
/// component (cos(inclination) != 0). Any unit of m_body.
double yaw_from_mag(const Eigen::Vector3d& mag_body, double phi, double theta,
                    const Eigen::Vector3d& reference_ned);

/// The sigma of a heading from the tilt-compensated field: the horizontal field's noise (variance
/// mag_var of the normalised field, per axis) and the tilt's sigma leaking through the
/// inclination, plus min_sigma_rad (the AHRS's initialisation; the fusion-timeout reset).
double yaw_sigma_from_mag(const Eigen::Vector3d& reference_ned, double mag_var, double tilt_sigma_rad,
                          double min_sigma_rad);

/// The magnetometer's fusion-timeout reset of the heading (docs/reliability.md, "Faults"): the
/// reading's heading at the current roll and pitch (yaw_from_mag), moved by whole turns next to
/// the current yaw (no 2 pi step in the estimate), with yaw_sigma_from_mag of one reading.
struct HeadingReset {
  double psi_rad{0.0};
  double sigma_rad{0.0};
};
HeadingReset heading_from_mag(const Eigen::Vector3d& mag_body, const Eigen::Vector3d& euler_rad, double tilt_sigma_rad,
                              const Eigen::Vector3d& reference_ned, double mag_var, double min_sigma_rad);

/// Position of the CoG from the six ranges (missing ones empty) at known attitude: each range
/// measures the axis its ray runs closest to (within 36.9 deg; a ray further off every axis is not
/// used), whatever the heading. A coordinate with no range is the room's centre; `counts` returns
/// the number of ranges used per axis.
Eigen::Vector3d position_from_ranges(const math::Room& room, const Eigen::Vector3d& euler_rad,
                                     const std::array<std::optional<double>, math::kIrSensorCount>& ranges_m,
                                     const std::array<Eigen::Vector3d, math::kIrSensorCount>& offsets_body_m,
                                     std::array<int, 3>& counts);

/// The means a filter is started from (initialise_from_samples): the specific force, the unit
/// magnetic field and each IR sensor's range over a still window. The one owner of these sums for
/// the three places that start the full filter from samples: replay::run_estimate (the log's
/// first window), sim::EstimatorSource (the held-still start of a flight) and
/// DivergenceSupervisor (its re-initialisation from the recent samples). Callers choose what
/// enters (finite, plausible); the sums run in arrival order.
class StillWindow {
 public:
  using Ranges = std::array<std::optional<double>, math::kIrSensorCount>;

  void add_acc(const Eigen::Vector3d& acc_m_s2) { acc_sum_ += acc_m_s2; ++n_acc_; }
  void add_unit_mag(const Eigen::Vector3d& mag_unit) { mag_sum_ += mag_unit; ++n_mag_; }
  void add_range(std::size_t sensor, double range_m) { ir_sum_[sensor] += range_m; ++ir_n_[sensor]; }
  /// Every IR reading present in `ranges_m`.
  void add_ranges(const Ranges& ranges_m) {
    for (std::size_t i = 0; i < ranges_m.size(); ++i) {
      if (ranges_m[i]) add_range(i, *ranges_m[i]);
    }
  }

  int acc_samples() const { return n_acc_; }
  int mag_samples() const { return n_mag_; }
  /// Means; precondition acc_samples() > 0 (mean_acc), mag_samples() > 0 (mean_mag).
  Eigen::Vector3d mean_acc() const { return acc_sum_ / n_acc_; }
  Eigen::Vector3d mean_mag() const { return mag_sum_ / n_mag_; }
  /// The mean range of every sensor in `mask` (bit i = sensor i) that has a reading; empty else.
  Ranges mean_ranges(std::uint8_t mask = 0x3F) const {
    Ranges r{};
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (ir_n_[i] > 0 && ((mask >> i) & 1u)) r[i] = ir_sum_[i] / ir_n_[i];
    }
    return r;
  }

 private:
  Eigen::Vector3d acc_sum_{0, 0, 0};
  Eigen::Vector3d mag_sum_{0, 0, 0};
  int n_acc_{0};
  int n_mag_{0};
  std::array<double, math::kIrSensorCount> ir_sum_{};
  std::array<int, math::kIrSensorCount> ir_n_{};
};

}  // namespace quadnav::estimation
