#pragma once
// A test-only plant for the control tests: rigid-body point mass with thrust along -z_body and
// the simplified rotational dynamics (3-32)-(3-34), Euler kinematics (3-2), RK4. Deliberately
// not the vehicle module: the controller is tested against a model written here.

#include <limits>

#include <Eigen/Core>

#include "quadnav/control/controller.hpp"
#include "quadnav/control/nav_state.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::control::testing {

/// Table 4-1 exactly, without the integral-separation bands, for tests of the integrators'
/// arithmetic on large errors.
inline ControllerParams table41_without_bands(ControllerParams p = {}) {
  for (PidParams* pid : {&p.roll, &p.pitch, &p.yaw, &p.x, &p.y, &p.z}) {
    pid->integral_band = std::numeric_limits<double>::infinity();
  }
  return p;
}

struct PlantParams {
  double mass_kg{0.53};
  double gravity_m_s2{9.806};
  double arm_m{0.232};
  double ixx_kg_m2{6.228e-3};
  double iyy_kg_m2{6.228e-3};
  double izz_kg_m2{1.121e-2};
};

using PlantVector = Eigen::Matrix<double, 12, 1>;
enum PlantIndex : int { kPos = 0, kVel = 3, kEuler = 6, kRate = 9 };

class Plant {
 public:
  explicit Plant(const PlantParams& p = {}) : p_(p) { x_.setZero(); }

  void set_state(const NavState& s) {
    x_.segment<3>(kPos) = s.position_ned_m;
    x_.segment<3>(kVel) = s.velocity_ned_m_s;
    x_.segment<3>(kEuler) = s.euler_rad;
    x_.segment<3>(kRate) = s.rate_body_rad_s;
  }

  [[nodiscard]] NavState nav_state() const {
    NavState s;
    s.position_ned_m = x_.segment<3>(kPos);
    s.velocity_ned_m_s = x_.segment<3>(kVel);
    s.euler_rad = x_.segment<3>(kEuler);
    s.euler_rad(math::kPsi) = math::wrap_pi(s.euler_rad(math::kPsi));
    s.rate_body_rad_s = x_.segment<3>(kRate);
    return s;
  }

  /// Time derivative of the state for inputs U = [U1, U2, U3, U4].
  [[nodiscard]] PlantVector derivative(const PlantVector& x, const Eigen::Vector4d& U) const {
    const Eigen::Vector3d euler = x.segment<3>(kEuler);
    const Eigen::Vector3d w = x.segment<3>(kRate);
    const Eigen::Matrix3d R = math::dcm_from_euler(euler);
    PlantVector dx;
    dx.segment<3>(kPos) = x.segment<3>(kVel);
    dx.segment<3>(kVel) =
        Eigen::Vector3d(0.0, 0.0, p_.gravity_m_s2) - (U(0) / p_.mass_kg) * R.col(2);
    dx.segment<3>(kEuler) = math::euler_rate_matrix(euler(0), euler(1)) * w;
    dx(kRate + 0) = ((p_.iyy_kg_m2 - p_.izz_kg_m2) * w(1) * w(2) + p_.arm_m * U(1)) / p_.ixx_kg_m2;
    dx(kRate + 1) = ((p_.izz_kg_m2 - p_.ixx_kg_m2) * w(2) * w(0) + p_.arm_m * U(2)) / p_.iyy_kg_m2;
    dx(kRate + 2) = ((p_.ixx_kg_m2 - p_.iyy_kg_m2) * w(0) * w(1) + U(3)) / p_.izz_kg_m2;
    return dx;
  }

  void step(const Eigen::Vector4d& U, double dt_s) {
    const PlantVector k1 = derivative(x_, U);
    const PlantVector k2 = derivative(x_ + 0.5 * dt_s * k1, U);
    const PlantVector k3 = derivative(x_ + 0.5 * dt_s * k2, U);
    const PlantVector k4 = derivative(x_ + dt_s * k3, U);
    x_ += dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }

  [[nodiscard]] const PlantParams& params() const { return p_; }

 private:
  PlantParams p_;
  PlantVector x_;
};

}  // namespace quadnav::control::testing
