// Result codes of the onboard parameter checks (no exceptions on the target).
#ifndef QUADNAV_ONBOARD_STATUS_HPP
#define QUADNAV_ONBOARD_STATUS_HPP

#include <stdint.h>

namespace quadnav {
namespace onboard {

enum class ParamStatus : uint8_t {
  ok = 0,
  bad_angle_limit,     // attitude: angle_limit outside [1, 32767]
  bad_angle_gain,      // attitude: angle_gain_q16 > 0 (K1 must be <= 0)
  bad_bias_gain,       // attitude: bias_gain_q32 < 0 (K2 must be >= 0)
  bad_bias_limit,      // attitude: bias_limit outside [0, 127]
  bad_rc_range,        // controller: an RC span is not positive or exceeds 4000 ticks
  bad_pwm_range,       // controller: pwm_min > pwm_max or outside [0, 32767]
  bad_setpoint_limit,  // controller: angle_setpoint_limit negative
};

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_STATUS_HPP
