#pragma once
// Helpers shared by the vehicle tests.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/math/rotation.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "quadnav/vehicle/params.hpp"

namespace quadnav::vehicle::test {

/// Uniform deviate in [lo, hi) from the raw generator (std distributions differ between
/// standard libraries; this does not).
inline double uniform(std::mt19937_64& gen, double lo, double hi) {
  const double unit = static_cast<double>(gen() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * unit;
}

inline Eigen::Quaterniond random_attitude(std::mt19937_64& gen, double max_tilt_rad) {
  return math::quat_from_euler(uniform(gen, -max_tilt_rad, max_tilt_rad),
                               uniform(gen, -max_tilt_rad, max_tilt_rad),
                               uniform(gen, -3.0, 3.0));
}

/// Voltages that hold each rotor at its current speed (3-38 at rest).
inline Eigen::Vector4d steady_voltages(const VehicleParams& p, const Eigen::Vector4d& omega) {
  Eigen::Vector4d u;
  for (int i = 0; i < 4; ++i) u(i) = motor_voltage_for_rotor_speed(p, omega(i));
  return u;
}

inline VehicleState hover_state(const VehicleParams& p) {
  VehicleState s;
  s.position_ned_m = Eigen::Vector3d(0.0, 0.0, -1.0);
  s.rotor_speed_rad_s.setConstant(p.hover_rotor_speed_rad_s());
  return s;
}

inline double rel_err(double a, double b) {
  const double scale = std::max(std::abs(a), std::abs(b));
  return scale > 0.0 ? std::abs(a - b) / scale : 0.0;
}

}  // namespace quadnav::vehicle::test
