#pragma once
// Mixer: control inputs U = [U1, U2, U3, U4] <-> rotor speeds, the simplified rotor model
// (3-35)-(3-37) and its inverse, (3-44) without the motor-voltage part (that belongs to the
// vehicle module). See docs/control.md, "Mixer" for the rotor layout and the saturation policy.

#include <array>

#include <Eigen/Core>

#include "quadnav/control/pid.hpp"

namespace quadnav::control {

/// Index of each control input in U.
enum InputIndex : int {
  kU1 = 0,  // total thrust, upwards along -z_body [N]
  kU2 = 1,  // roll force [N]; roll moment = l U2 (3-32)
  kU3 = 2,  // pitch force [N]; pitch moment = l U3 (3-33)
  kU4 = 3,  // yaw moment [N m] (3-34)
};

struct MixerParams {
  double thrust_factor_N_s2{3.13e-5};  // b, App. A-1, T_i = b Omega_i^2 (3-35)
  double drag_factor_N_m_s2{7.5e-7};   // d, App. A-1, M_Qi = d Omega_i^2 (3-36)
  double rotor_speed_min_rad_s{0.0};   // Omega_min >= 0
  double rotor_speed_max_rad_s{600.0};  // Omega_max > Omega_min
};

/// Throws std::invalid_argument naming the field.
void validate(const MixerParams& params);

struct MixerResult {
  Eigen::Vector4d rotor_speed_cmd_rad_s{0.0, 0.0, 0.0, 0.0};  // in [Omega_min, Omega_max]
  Eigen::Vector4d U_achieved{0.0, 0.0, 0.0, 0.0};  // (3-37) of rotor_speed_cmd_rad_s
  // Motor i saturated: its unconstrained Omega_i^2 from (3-44) lay outside the limits.
  std::array<bool, 4> saturated{false, false, false, false};
  // Per input, the direction in which the demand was cut (kUpper: U_achieved < U).
  std::array<Saturation, 4> input_saturation{Saturation::kNone, Saturation::kNone,
                                             Saturation::kNone, Saturation::kNone};
};

class Mixer {
 public:
  explicit Mixer(const MixerParams& params = {});

  /// Forward map (3-37), corrected: U from rotor speeds.
  [[nodiscard]] Eigen::Vector4d inputs_from_rotor_speeds(
      const Eigen::Vector4d& rotor_speed_rad_s) const;

  /// Unconstrained inverse of (3-37) (the matrix of (3-44), corrected): Omega_i^2 from U.
  /// Entries may be negative or above Omega_max^2.
  [[nodiscard]] Eigen::Vector4d rotor_speeds_squared_from_inputs(const Eigen::Vector4d& U) const;

  /// Rotor speed commands within limits. Exact whenever U is feasible; otherwise the
  /// priority is roll/pitch (U2, U3, scaled by one factor if even they do not fit) > thrust
  /// U1 (the nearest feasible collective) > yaw U4 (the nearest feasible value between 0 and
  /// the demand). See docs/control.md.
  /// Deterministic, no allocation.
  [[nodiscard]] MixerResult mix(const Eigen::Vector4d& U) const;

  /// Largest total thrust the rotors can give, 4 b Omega_max^2 [N].
  [[nodiscard]] double max_thrust_N() const;
  [[nodiscard]] const MixerParams& params() const { return params_; }

 private:
  MixerParams params_;
};

}  // namespace quadnav::control
