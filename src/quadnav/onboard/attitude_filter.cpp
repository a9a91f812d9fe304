#include "quadnav/onboard/attitude_filter.hpp"

namespace quadnav {
namespace onboard {

ParamStatus attitude_params_check(const AttitudeAxisParams& params) {
  if (params.angle_limit < 1) return ParamStatus::bad_angle_limit;
  // K1 < 0 pulls the angle toward the measurement, K2 >= 0 moves the bias the right way;
  // with other signs the filter diverges (overflow is excluded for any gains).
  if (params.angle_gain_q16 > 0) return ParamStatus::bad_angle_gain;
  if (params.bias_gain_q32 < 0) return ParamStatus::bad_bias_gain;
  if (params.bias_limit < 0 || params.bias_limit > 127) return ParamStatus::bad_bias_limit;
  return ParamStatus::ok;
}

void attitude_axis_step(const AttitudeAxisParams& params, AttitudeAxisState& state,
                        int16_t rate_counts, int16_t acc_counts) {
  attitude_axis_update<int32_t>(params, state.angle_q8, state.bias_q24, rate_counts,
                                acc_counts);
}

}  // namespace onboard
}  // namespace quadnav
