#pragma once
// Parallel PID (4-1) in the thesis's sign form, with output limits and anti-windup.
// See docs/control.md, "PID".

#include <limits>

namespace quadnav::control {

/// Direction in which an actuator downstream of a controller could not follow its command
/// (e.g. the mixer cut the demand). Fed back so that the integrator does not wind up.
enum class Saturation : int { kLower = -1, kNone = 0, kUpper = 1 };

struct PidParams {
  double kp{0.0};  // proportional gain [output / error]
  double ki{0.0};  // integral gain [output / (error s)]
  double kd{0.0};  // derivative gain [output / (error / s)]
  // |integral of e dt| is clamped to this [error unit * s]; >= 0, may be +inf.
  double integral_limit{std::numeric_limits<double>::infinity()};
  double output_min{-std::numeric_limits<double>::infinity()};  // [output unit]
  double output_max{std::numeric_limits<double>::infinity()};   // [output unit]
  // Integral separation: integrate only while |e| <= this [error unit]; +inf = always. Keeps a
  // large transient (a take-off, a recovery from a push) out of an integrator whose job is a
  // small steady bias, so its slow mode is not loaded by the transient.
  double integral_band{std::numeric_limits<double>::infinity()};
  // Stop integrating while the output is saturated in the direction the integration
  // would push it (conditional integration). Off only to measure what it buys.
  bool conditional_integration{true};
};

/// Throws std::invalid_argument naming the field if the parameters are unusable:
/// non-finite gains, negative or NaN integral limit, NaN limits, output_min > output_max.
void validate(const PidParams& params, const char* name = "pid");

/// u = sat(-kp e - ki I - kd e_dot), I = integral of e dt, e = x - x_d (the sign form of
/// (4-2)...(4-6), (4-9)). The caller supplies e_dot (a measured rate minus the reference
/// rate), so there is no numerical differentiation and no derivative kick.
/// Deterministic, no allocation.
class Pid {
 public:
  explicit Pid(const PidParams& params = {});

  /// One step. dt_s > 0. `downstream` reports whether the actuator fed by the previous
  /// output was limited, and in which direction (Saturation::kUpper: it could not give more).
  /// Integration is forward Euler: I_k = I_{k-1} + e_k dt, then clamped to +-integral_limit.
  double update(double error, double error_rate, double dt_s,
                Saturation downstream = Saturation::kNone);

  /// Zero the integral and the stored output.
  void reset();

  [[nodiscard]] double integral() const { return integral_; }
  [[nodiscard]] double output() const { return output_; }
  /// True when the last output was clipped to output_min or output_max.
  [[nodiscard]] bool output_clipped() const { return clipped_; }
  [[nodiscard]] const PidParams& params() const { return params_; }

 private:
  PidParams params_;
  double integral_{0.0};
  double output_{0.0};
  bool clipped_{false};
};

}  // namespace quadnav::control
