#pragma once
// The velocity the position loops' D terms use when the controller flies on an estimate (not in
// the thesis; docs/control.md, "Flying on the estimate"). Per NED axis a third-order observer over
// [position, velocity, disturbance acceleration]:
//
//   predict over dt:  a = g e3 - (F / m) R(eta) e3        the thrust along -z body, (3-5), (3-31)
//                     p += v dt + (a + d) dt^2 / 2,  v += (a + d) dt
//   correct:          r = p_nav - p;  p += l1 r,  v += l2 r,  d += l3 r
//
// It takes the position and the attitude from the NavState and the acceleration from the thrust the
// controller itself commanded, not from the accelerometer: the in-loop filter's velocity integrates
// the A-2 accelerometer (1.5 m/s^2 white noise) along an attitude that is wrong by the filter's
// tilt error, so it carries 0.1 m/s of error at 0.2...2 Hz that its IR-anchored position does not.
// d absorbs what the thrust model leaves out: the tilt error of the estimate (g times it), drag, a
// thrust-factor mismatch. The error dynamics have a triple pole at z = exp(-bandwidth dt), whatever
// the commands (the observer's model and the controller's use the same thrust).

#include <Eigen/Core>

namespace quadnav::control {

struct VelocityObserverParams {
  // 0: off, the NavState's velocity is used as given (the thesis, and every flight on the truth).
  // > 0: the observer's bandwidth [rad/s]; its error poles are a triple pole at exp(-bandwidth dt).
  double bandwidth_rad_s{0.0};
};

/// Throws std::invalid_argument naming the field: a negative, NaN or infinite bandwidth.
void validate(const VelocityObserverParams& params, const char* name = "velocity_observer");

/// The discrete gains (l1, l2, l3) that put the error poles of the predict-correct observer above
/// at a triple pole z_o = exp(-bandwidth dt): l1 = 1 - z_o^3, l2 = 3 (1 - z_o)^2 (1 + z_o) / (2 dt),
/// l3 = (1 - z_o)^3 / dt^2 (det(zI - A(I - L C)) = (z - z_o)^3 for A the constant-acceleration step).
Eigen::Vector3d velocity_observer_gains(double bandwidth_rad_s, double dt_s);

class VelocityObserver {
 public:
  VelocityObserver(const VelocityObserverParams& params, double mass_kg, double gravity_m_s2);

  [[nodiscard]] bool enabled() const { return params_.bandwidth_rad_s > 0.0; }

  /// One tick: predict from the last tick over dt_s (> 0) with the thrust set there, then correct
  /// with the measured position. The first call after construction or reset() starts the observer
  /// at the measured position and velocity with no disturbance. Returns the velocity estimate.
  const Eigen::Vector3d& update(const Eigen::Vector3d& position_ned_m, const Eigen::Vector3d& velocity_ned_m_s,
                                double dt_s);
  /// The thrust commanded at this tick [N], along -z of the body at `euler_rad` [phi, theta, psi];
  /// it acts until the next update(). (The rotors deliver it with a lag, 0.085 s around hover,
  /// docs/model.md; d absorbs that.)
  void set_thrust(double thrust_N, const Eigen::Vector3d& euler_rad);
  void reset();

  [[nodiscard]] const Eigen::Vector3d& position_ned_m() const { return p_; }
  [[nodiscard]] const Eigen::Vector3d& velocity_ned_m_s() const { return v_; }
  /// d: the acceleration the thrust model does not explain [m/s^2].
  [[nodiscard]] const Eigen::Vector3d& disturbance_ned_m_s2() const { return d_; }
  [[nodiscard]] const VelocityObserverParams& params() const { return params_; }

 private:
  VelocityObserverParams params_;
  double mass_kg_;
  double gravity_m_s2_;
  bool started_{false};
  bool have_thrust_{false};
  Eigen::Vector3d p_{0, 0, 0}, v_{0, 0, 0}, d_{0, 0, 0};
  double thrust_N_{0.0};                  // commanded at the last tick
  Eigen::Vector3d thrust_axis_{0, 0, 1};  // body z in NED at the last tick
};

}  // namespace quadnav::control
