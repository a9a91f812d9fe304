#pragma once
// The simplified rotor model's map between the control inputs U = [U1 N, U2 N, U3 N, U4 N m] and
// the squared rotor speeds (3-35)...(3-37), inverted as in (3-44): one definition for the mixer
// (control) and the motor inversion (vehicle). Rotors 1 front, 2 right, 3 rear, 4 left.

#include <Eigen/Core>

namespace quadnav::math {

/// (3-44) corrected, inner matrix (rows = rotors 1..4): Omega_i^2 from U, with thrust factor b
/// [N s^2] and drag factor d [N m s^2]. Unconstrained: entries may be negative.
inline Eigen::Vector4d rotor_speeds_squared_from_inputs(double b, double d, const Eigen::Vector4d& U) {
  const double collective = U(0) / (4.0 * b);
  const double roll = U(1) / (2.0 * b);   // (3-37) corrected: U2 = b(-O2^2 + O4^2)
  const double pitch = U(2) / (2.0 * b);  // U3 = b(O1^2 - O3^2)
  const double yaw = U(3) / (4.0 * d);    // (3-44) prints 1/(4b) here: wrong units
  return {collective + pitch - yaw, collective - roll + yaw, collective - pitch - yaw, collective + roll + yaw};
}

}  // namespace quadnav::math
