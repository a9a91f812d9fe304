#include "quadnav/estimation/initialisation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {

Eigen::Vector2d roll_pitch_from_accel(const Eigen::Vector3d& acc_m_s2) {
  if (!acc_m_s2.allFinite() || acc_m_s2.norm() == 0.0) {
    throw std::invalid_argument("roll_pitch_from_accel: accelerometer sample is zero or non-finite");
  }
  const double phi = std::atan2(-acc_m_s2.y(), -acc_m_s2.z());
  const double theta = std::atan2(acc_m_s2.x(), std::hypot(acc_m_s2.y(), acc_m_s2.z()));
  return {phi, theta};
}

double yaw_from_mag(const Eigen::Vector3d& mag_body, double phi, double theta,
                    const Eigen::Vector3d& reference_ned) {
  if (!mag_body.allFinite() || mag_body.norm() == 0.0) {
    throw std::invalid_argument("yaw_from_mag: magnetometer sample is zero or non-finite");
  }
  if (std::hypot(reference_ned.x(), reference_ned.y()) < 1e-6) {
    throw std::invalid_argument("yaw_from_mag: reference field has no horizontal component");
  }
  // m_body = Rx^T Ry^T Rz^T m_ned, so Ry Rx m_body = Rz(psi)^T m_ned.
  const Eigen::Matrix3d tilt = math::dcm_from_euler(phi, theta, 0.0);  // Ry(theta) Rx(phi)
  const Eigen::Vector3d level = tilt * mag_body;
  // Rz^T m: [c mx + s my, -s mx + c my] -> angle(level) = angle(m_ned) - psi.
  return math::wrap_pi(std::atan2(reference_ned.y(), reference_ned.x()) -
                       std::atan2(level.y(), level.x()));
}

double yaw_sigma_from_mag(const Eigen::Vector3d& reference_ned, double mag_var, double tilt_sigma_rad,
                          double min_sigma_rad) {
  const double horizontal = std::hypot(reference_ned.x(), reference_ned.y());
  const double tan_incl = std::abs(reference_ned.z()) / horizontal;
  return std::hypot(std::sqrt(mag_var) / horizontal, tilt_sigma_rad * tan_incl) + min_sigma_rad;
}

HeadingReset heading_from_mag(const Eigen::Vector3d& mag_body, const Eigen::Vector3d& euler_rad, double tilt_sigma_rad,
                              const Eigen::Vector3d& reference_ned, double mag_var, double min_sigma_rad) {
  const double psi = yaw_from_mag(mag_body, euler_rad(0), euler_rad(1), reference_ned);
  return {euler_rad(2) + math::wrap_pi(psi - euler_rad(2)),
          yaw_sigma_from_mag(reference_ned, mag_var, tilt_sigma_rad, min_sigma_rad)};
}

namespace {
constexpr double kMinAxisCosine = 0.8;  // cos(36.9 deg)
}  // namespace

Eigen::Vector3d position_from_ranges(const math::Room& room, const Eigen::Vector3d& euler_rad,
                                     const std::array<std::optional<double>, math::kIrSensorCount>& ranges_m,
                                     const std::array<Eigen::Vector3d, math::kIrSensorCount>& offsets_body_m,
                                     std::array<int, 3>& counts) {
  const Eigen::Matrix3d R = math::dcm_from_euler(euler_rad(0), euler_rad(1), euler_rad(2));
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  counts = {0, 0, 0};
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    const auto& range = ranges_m[static_cast<std::size_t>(s)];
    if (!range || !std::isfinite(*range)) continue;
    const auto sensor = static_cast<math::IrSensor>(s);
    const Eigen::Vector3d dir = R * math::ir_axis_body(sensor);
    // The wall the ray meets: the one across the axis it runs closest to, on its side (at the
    // thesis's small angles the sensor's own wall (5-9); a heading of 90 deg turns X1 onto a y
    // wall). A ray more than ~37 deg off every axis (|dir_k| < 0.8) could meet either of two walls
    // near a corner, whatever the position: not used.
    int k = 0;
    dir.cwiseAbs().maxCoeff(&k);
    if (std::abs(dir(k)) < kMinAxisCosine) continue;
    const math::Wall wall = math::wall_across(k, dir(k) > 0.0);
    const Eigen::Vector3d mount = R * offsets_body_m[static_cast<std::size_t>(s)];
    // c = p_k + mount_k + t dir_k  ->  p_k = c - t dir_k - mount_k
    sum(k) += math::wall_coordinate(room, wall) - *range * dir(k) - mount(k);
    ++counts[static_cast<std::size_t>(k)];
  }
  const Eigen::Vector3d centre(0.5 * room.x_room_m, 0.5 * room.y_room_m, -0.5 * room.z_room_m);
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    const int n = counts[static_cast<std::size_t>(k)];
    p(k) = n > 0 ? sum(k) / n : centre(k);
  }
  return p;
}

Eigen::Vector3d unit_reference_field(const std::optional<Eigen::Vector3d>& override_ned, const math::Room& room,
                                     double inclination_rad, double declination_rad, const char* who) {
  if (override_ned) {
    const double n = override_ned->norm();
    if (!(n > 0.0) || !override_ned->allFinite()) {
      throw std::invalid_argument(std::string(who) + ": mag_reference_ned must be finite and non-zero");
    }
    return *override_ned / n;
  }
  return math::magnetic_reference_ned(room, inclination_rad, declination_rad);
}

}  // namespace quadnav::estimation
