#include "quadnav/control/pid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace quadnav::control {

void validate(const PidParams& params, const char* name) {
  const std::string prefix = std::string(name) + ".";
  auto require = [&](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(prefix + field + ": " + what);
  };
  require(std::isfinite(params.kp), "kp", "must be finite");
  require(std::isfinite(params.ki), "ki", "must be finite");
  require(std::isfinite(params.kd), "kd", "must be finite");
  require(params.integral_limit >= 0.0, "integral_limit", "must be >= 0 (may be +inf)");
  require(params.integral_band >= 0.0, "integral_band", "must be >= 0 (may be +inf)");
  require(!std::isnan(params.output_min), "output_min", "must not be NaN");
  require(!std::isnan(params.output_max), "output_max", "must not be NaN");
  require(params.output_min <= params.output_max, "output_min",
          "must be <= output_max");
}

Pid::Pid(const PidParams& params) : params_(params) { validate(params_); }

double Pid::update(double error, double error_rate, double dt_s, Saturation downstream) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("Pid::update: dt_s must be finite and > 0");
  }
  if (!std::isfinite(error) || !std::isfinite(error_rate)) {
    throw std::invalid_argument("Pid::update: error and error_rate must be finite");
  }
  const PidParams& p = params_;
  const double pd = -p.kp * error - p.kd * error_rate;  // (4-1) P and D terms, sign form

  bool integrate = std::abs(error) <= p.integral_band;
  if (p.conditional_integration) {
    // Where the output stands before this step's integration, and which way integrating
    // e would move it: d u = -ki e dt.
    const double u_before = pd - p.ki * integral_;
    const double push = -p.ki * error;
    const bool high = u_before > p.output_max || downstream == Saturation::kUpper;
    const bool low = u_before < p.output_min || downstream == Saturation::kLower;
    if ((high && push > 0.0) || (low && push < 0.0)) integrate = false;
  }
  if (integrate) {
    integral_ += error * dt_s;
    integral_ = std::clamp(integral_, -p.integral_limit, p.integral_limit);
  }

  const double u = pd - p.ki * integral_;  // (4-1)
  output_ = std::clamp(u, p.output_min, p.output_max);
  clipped_ = output_ != u;
  return output_;
}

void Pid::reset() {
  integral_ = 0.0;
  output_ = 0.0;
  clipped_ = false;
}

}  // namespace quadnav::control
