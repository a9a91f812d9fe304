#pragma once
// The cascaded controller of 4-3: altitude (4-9, 4-10), nested horizontal position
// (4-5...4-8), attitude (4-2...4-4) and the mixer. Sign conventions and the deviations from
// the thesis are in docs/control.md.

#include <array>

#include <Eigen/Core>

#include "quadnav/control/mixer.hpp"
#include "quadnav/control/nav_state.hpp"
#include "quadnav/control/pid.hpp"
#include "quadnav/control/trajectory.hpp"
#include "quadnav/control/velocity_observer.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::control {

/// Gains default to Table 4-1. Each PID uses e = x - x_d and u = -kp e - ki I - kd e_dot.
struct ControllerParams {
  // Integral separation bands (docs/control.md, "Anti-windup"): the attitude integrators act on
  // errors below 1 deg, the height integrator below 0.1 m. Table 4-1's integrators have slow modes
  // (z: 15 s, roll/pitch: 3 s) that a large transient would otherwise load for a long time.
  static constexpr double kAttitudeBand = 0.017453292519943295;  // 1 deg [rad]

  double mass_kg{0.53};        // m, App. A-1 (the simulator fills it from the vehicle)
  double gravity_m_s2{9.806};  // g, App. A-1

  // (4-3) roll -> U2 [N] from phi error [rad]; integral limit [rad s].
  PidParams roll{.kp = 0.9, .ki = 0.3, .kd = 0.2, .integral_limit = 0.5, .integral_band = kAttitudeBand};
  // (4-4) pitch -> U3 [N] from theta error [rad].
  PidParams pitch{.kp = 0.9, .ki = 0.3, .kd = 0.2, .integral_limit = 0.5, .integral_band = kAttitudeBand};
  // (4-2) yaw -> U4 [N m] from the wrapped psi error [rad].
  PidParams yaw{.kp = 0.06, .ki = 0.01, .kd = 0.02, .integral_limit = 1.0, .integral_band = kAttitudeBand};
  // (4-5) x -> U_x [rad] from x error [m]; output limits = per-axis tilt limit.
  PidParams x{.kp = -0.09, .ki = 0.0, .kd = -0.1, .integral_limit = 1.0,
              .output_min = -math::deg_to_rad(20.0), .output_max = math::deg_to_rad(20.0)};
  // (4-6) y -> U_y [rad] from y error [m].
  PidParams y{.kp = 0.09, .ki = 0.0, .kd = 0.1, .integral_limit = 1.0,
              .output_min = -math::deg_to_rad(20.0), .output_max = math::deg_to_rad(20.0)};
  // (4-9) in height h = -z: r1 [N] from (h - h_d) [m], integral limit [m s]. The controller
  // further limits r1 to [-m g, 4 b Omega_max^2 - m g].
  PidParams z{.kp = 8.0, .ki = 0.5, .kd = 10.0, .integral_limit = 2.0, .integral_band = 0.1};

  double tilt_limit_rad{math::deg_to_rad(20.0)};  // |(phi_d, theta_d)| <= this
  double min_cos_tilt{0.5};  // floor on cos(phi) cos(theta) in (4-10), in (0, 1]

  // Not in the thesis, off here (the Table 4-1 controller flown on the truth); the design for
  // flying on an estimate (EstimateLoops) turns them on. docs/control.md, "Flying on the estimate".
  // The velocity of the x, y and z loops' D terms: off = the NavState's velocity.
  VelocityObserverParams velocity_observer{};
  // Add the reference's acceleration: U_x += -a_n / g, U_y += a_e / g, r1 += -m a_d (the inverse of
  // the small-angle maps of (4-5)...(4-10)); non-zero only for minimum-jerk trajectories.
  bool acceleration_feedforward{false};
  // Cancel the observer's disturbance acceleration d (needs the observer): U_x += d_n / g,
  // U_y -= d_e / g, r1 += m d_d.
  bool disturbance_feedforward{false};

  MixerParams mixer{};
};

/// The loops of the cascade as designed for flying on the in-loop estimate (docs/control.md,
/// "Flying on the estimate", where the numbers are derived; not in the thesis):
///   x, y:  PD on the estimated position and the observer's velocity, a critically damped double
///          pole at -2 rad/s with an ideal inner loop (g Kp = w^2, g Kd = 2 w); no Ki: the
///          observer's disturbance (the estimate's tilt error times g, 0.1...0.5 Hz) is cancelled
///          instead, at the observer's 6 rad/s (3 w) rather than at an integrator's slow mode;
///   roll, pitch: Table 4-1 with Kd doubled and Kp, Ki by 4/3 (Ki/Kp kept at 1/3): 24 deg of
///          phase lag at 2 rad/s instead of 36, and damping left for the simplified model;
///   yaw, z: Table 4-1 (z with the observer's velocity and disturbance);
///   the reference's acceleration fed forward.
struct EstimateLoops {
  static constexpr double kAttitudeBand = ControllerParams::kAttitudeBand;
  PidParams roll{.kp = 1.2, .ki = 0.4, .kd = 0.4, .integral_limit = 0.5, .integral_band = kAttitudeBand};
  PidParams pitch{.kp = 1.2, .ki = 0.4, .kd = 0.4, .integral_limit = 0.5, .integral_band = kAttitudeBand};
  PidParams yaw{.kp = 0.06, .ki = 0.01, .kd = 0.02, .integral_limit = 1.0, .integral_band = kAttitudeBand};
  PidParams x{.kp = -0.408, .ki = 0.0, .kd = -0.408, .integral_limit = 1.0};
  PidParams y{.kp = 0.408, .ki = 0.0, .kd = 0.408, .integral_limit = 1.0};
  PidParams z{.kp = 8.0, .ki = 0.5, .kd = 10.0, .integral_limit = 2.0, .integral_band = 0.1};
  VelocityObserverParams velocity_observer{.bandwidth_rad_s = 6.0};
  bool acceleration_feedforward{true};
  bool disturbance_feedforward{true};
};

/// `base` (its vehicle numbers, limits and mixer) with the loops of `loops`; the x and y output
/// limits are base's tilt limit, as for the Table 4-1 loops.
ControllerParams with_loops(const ControllerParams& base, const EstimateLoops& loops);

/// Throws std::invalid_argument naming the field.
void validate(const ControllerParams& params);

struct ControllerOutput {
  Eigen::Vector4d U{0.0, 0.0, 0.0, 0.0};           // requested [U1 N, U2 N, U3 N, U4 N m]
  Eigen::Vector4d U_achieved{0.0, 0.0, 0.0, 0.0};  // what rotor_speed_cmd_rad_s gives (3-37)
  Eigen::Vector4d rotor_speed_cmd_rad_s{0.0, 0.0, 0.0, 0.0};  // Omega_1..4, within limits
  std::array<bool, 4> saturated{false, false, false, false};  // per motor, see MixerResult
  std::array<Saturation, 4> input_saturation{Saturation::kNone, Saturation::kNone,
                                             Saturation::kNone, Saturation::kNone};
  double phi_d{0.0};    // desired roll [rad], (4-7) corrected, tilt-limited
  double theta_d{0.0};  // desired pitch [rad], (4-8) corrected, tilt-limited
  double psi_d{0.0};    // desired yaw [rad], from the reference
  double u_x{0.0};      // (4-5) [rad]
  double u_y{0.0};      // (4-6) [rad]
  double r1_N{0.0};     // (4-9) [N]
};

/// Which loop's PID, for diagnostics.
enum class Loop : int { kX = 0, kY, kZ, kRoll, kPitch, kYaw };

class CascadedController {
 public:
  explicit CascadedController(const ControllerParams& params = {});

  /// One control step of length dt_s > 0. Throws std::invalid_argument on a non-finite
  /// state or reference. Deterministic, no allocation.
  ControllerOutput update(const NavState& state, const Reference& reference, double dt_s);

  /// Zero every integrator and forget the last mixer saturation.
  void reset();

  [[nodiscard]] const Pid& pid(Loop loop) const;
  [[nodiscard]] const ControllerParams& params() const { return params_; }
  [[nodiscard]] const Mixer& mixer() const { return mixer_; }
  [[nodiscard]] const VelocityObserver& velocity_observer() const { return observer_; }

 private:
  ControllerParams params_;
  Mixer mixer_;
  Pid x_, y_, z_, roll_, pitch_, yaw_;
  VelocityObserver observer_;
  // The mixer's cuts of the last step, fed back to the attitude and altitude integrators.
  double last_phi_d_{0.0};
  double last_theta_d_{0.0};
  bool have_last_attitude_cmd_{false};
  std::array<Saturation, 4> last_input_saturation_{Saturation::kNone, Saturation::kNone,
                                                   Saturation::kNone, Saturation::kNone};
};

}  // namespace quadnav::control
