#include "quadnav/onboard/flight_slot.hpp"

namespace quadnav {
namespace onboard {

ParamStatus flight_params_check(const FlightParams& params) {
  ParamStatus s = attitude_params_check(params.roll);
  if (s != ParamStatus::ok) return s;
  s = attitude_params_check(params.pitch);
  if (s != ParamStatus::ok) return s;
  return controller_params_check(params.control);
}

void flight_slot_step(const FlightParams& params, FlightState& state, const SlotInput& input,
                      SlotOutput& output) {
  const int16_t p = counts_minus_zero(input.gyro_x, params.zero.gyro_x);
  const int16_t q = counts_minus_zero(input.gyro_y, params.zero.gyro_y);
  const int16_t r = counts_minus_zero(input.gyro_z, params.zero.gyro_z);
  // Roll from p and A_y, pitch from q and A_x (section 8-2).
  attitude_axis_step(params.roll, state.roll, p, counts_minus_zero(input.acc_y, params.zero.acc_y));
  attitude_axis_step(params.pitch, state.pitch, q,
                     counts_minus_zero(input.acc_x, params.zero.acc_x));

  AttitudeEstimate& est = output.estimate;
  est.roll_units = attitude_angle_units(state.roll);
  est.pitch_units = attitude_angle_units(state.pitch);
  est.rate_roll_counts = attitude_corrected_rate(state.roll, p);
  est.rate_pitch_counts = attitude_corrected_rate(state.pitch, q);
  est.rate_yaw_counts = r;

  if (params.yaw_mode == YawMode::tilt_compensated) {
    est.yaw_bam = yaw_tilt_compensated_bam(input.mag_x, input.mag_y, input.mag_z,
                                           attitude_units_to_bam(params.roll, est.roll_units),
                                           attitude_units_to_bam(params.pitch, est.pitch_units));
  } else {
    est.yaw_bam = yaw_small_angle_bam(input.mag_x, input.mag_y);
  }
  controller_step(params.control, input.command, est, output.control);
}

}  // namespace onboard
}  // namespace quadnav
