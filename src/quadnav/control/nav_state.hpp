#pragma once
// What the controller reads each tick, from the truth or from an estimator.

#include <Eigen/Core>

namespace quadnav::control {

struct NavState {
  Eigen::Vector3d position_ned_m{0.0, 0.0, 0.0};    // x north, y east, z down
  Eigen::Vector3d velocity_ned_m_s{0.0, 0.0, 0.0};  // earth-frame velocity (3-3)
  Eigen::Vector3d euler_rad{0.0, 0.0, 0.0};         // [phi, theta, psi], 3-2-1
  Eigen::Vector3d rate_body_rad_s{0.0, 0.0, 0.0};   // [p, q, r], body FRD
  // Whether the source vouches for the horizontal position and for the height (an estimate's
  // validity, estimation/validity.hpp). Not valid: the controller does not fly on it; it holds
  // the attitude level (horizontal) or the hover thrust (height) instead.
  bool horizontal_valid{true};
  bool altitude_valid{true};
};

}  // namespace quadnav::control
