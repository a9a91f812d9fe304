#pragma once
// Initial state from the first samples: roll and pitch from the accelerometer (gravity only,
// (6-27a..c) inverted), yaw from the tilt-compensated magnetometer, position from the IR ranges
// (each axis from its pair X1/X2, Y1/Y2, Z1/Z2 assuming every sensor sees its own wall, as near
// level and aligned with the room, 5-4-2).

#include <array>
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

/// Position of the CoG from the six ranges (missing ones empty) at known attitude. A coordinate
/// with no range is the room's centre; `counts` returns the number of ranges used per axis.
Eigen::Vector3d position_from_ranges(const math::Room& room, const Eigen::Vector3d& euler_rad,
                                     const std::array<std::optional<double>, 6>& ranges_m,
                                     const std::array<Eigen::Vector3d, 6>& offsets_body_m,
                                     std::array<int, 3>& counts);

}  // namespace quadnav::estimation
