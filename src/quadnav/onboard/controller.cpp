#include "quadnav/onboard/controller.hpp"

namespace quadnav {
namespace onboard {

ParamStatus controller_params_check(const ControllerParams& params) {
  if (params.rc_stick_span_ticks == 0 || params.rc_stick_span_ticks > 4000 ||
      params.rc_throttle_span_ticks == 0 || params.rc_throttle_span_ticks > 4000) {
    return ParamStatus::bad_rc_range;
  }
  if (params.pwm_min < 0 || params.pwm_min > params.pwm_max) return ParamStatus::bad_pwm_range;
  if (params.roll_setpoint_limit < 0 || params.pitch_setpoint_limit < 0) {
    return ParamStatus::bad_setpoint_limit;
  }
  return ParamStatus::ok;
}

void controller_step(const ControllerParams& params, const ControllerCommand& command,
                     const AttitudeEstimate& estimate, ControllerOutput& output) {
  controller_update<int32_t>(params, command, estimate, output);
}

}  // namespace onboard
}  // namespace quadnav
