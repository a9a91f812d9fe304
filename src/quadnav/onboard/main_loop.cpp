#include "quadnav/onboard/main_loop.hpp"

namespace quadnav {
namespace onboard {

const Input kAdcReadOrder[kAdcCycleLength] = {
    Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::acc_x, Input::acc_y, Input::acc_z,
    Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::battery, Input::channel_1,
    Input::channel_2, Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::channel_3,
    Input::channel_4, Input::channel_5, Input::gyro_x, Input::gyro_y, Input::gyro_z,
    Input::channel_6, Input::channel_7, Input::channel_8,
};

namespace {

constexpr int index_of(Input in) { return static_cast<int>(in); }

bool is_adc(Input in) { return index_of(in) <= index_of(Input::channel_8); }

}  // namespace

MainLoopModel::MainLoopModel(const FlightParams& params, const MainLoopTiming& timing,
                             uint64_t start_time_us)
    : params_(params),
      timing_(timing),
      start_us_(start_time_us),
      next_rc_us_(start_time_us + timing.rc_period_us),
      next_mag_us_(start_time_us + timing.mag_axis_period_us),
      next_downlink_reset_us_(start_time_us) {
  rc_active_ = RcCommand{};
  rc_receiver_ = RcCommand{};
  for (uint16_t& v : latest_) v = 0;
}

uint64_t MainLoopModel::adc_time_us(uint64_t conversion) const {
  return start_us_ + (conversion + 1) * timing_.adc_conversion_us_num / timing_.adc_conversion_us_den;
}

Request MainLoopModel::next_request() const {
  const uint64_t t_adc = adc_time_us(conversions_done_);
  Request r;
  r.time_us = t_adc;
  r.input = kAdcReadOrder[conversions_done_ % kAdcCycleLength];
  if (next_mag_us_ <= r.time_us) {
    r.time_us = next_mag_us_;
    r.input = static_cast<Input>(index_of(Input::mag_x) + mag_axis_);
  }
  // A new RC frame delivers its four channels at the same microsecond.
  if (next_rc_us_ <= r.time_us) {
    r.time_us = next_rc_us_;
    r.input = static_cast<Input>(index_of(Input::rc_throttle) + rc_channel_);
  }
  return r;
}

bool MainLoopModel::provide(int32_t value) {
  const Request r = next_request();
  const int idx = index_of(r.input);
  if (is_adc(r.input)) {
    latest_[idx] = static_cast<uint16_t>(clamp<int32_t>(value, 0, 1023));
  } else if (r.input == Input::mag_x || r.input == Input::mag_y || r.input == Input::mag_z) {
    latest_[idx] = static_cast<uint16_t>(sat16(value));  // two's complement word
    mag_axis_ = static_cast<uint8_t>((mag_axis_ + 1) % 3);
    next_mag_us_ += timing_.mag_axis_period_us;
    if (nav_ != nullptr && mag_axis_ == 0) {  // z read: a complete triad for the navigation task
      const int16_t triad[3] = {wrap16(latest_[index_of(Input::mag_x)]), wrap16(latest_[index_of(Input::mag_y)]),
                                wrap16(latest_[index_of(Input::mag_z)])};
      navigator_mag(*nav_, triad);
    }
    return false;
  } else {
    const uint16_t ticks = static_cast<uint16_t>(clamp<int32_t>(value, 0, 65535));
    latest_[idx] = ticks;
    switch (r.input) {
      case Input::rc_throttle: rc_receiver_.throttle_ticks = ticks; break;
      case Input::rc_roll: rc_receiver_.roll_ticks = ticks; break;
      case Input::rc_pitch: rc_receiver_.pitch_ticks = ticks; break;
      default: rc_receiver_.yaw_ticks = ticks; break;
    }
    if (++rc_channel_ == 4) {  // frame complete: the flag of section 8-1
      rc_channel_ = 0;
      rc_flag_ = true;
      next_rc_us_ += timing_.rc_period_us;
    }
    return false;
  }
  ++conversions_done_;
  if (conversions_done_ % kAdcPackLength != 0) return false;
  run_iteration(r.time_us);
  return true;
}

void MainLoopModel::run_iteration(uint64_t time_us) {
  LoopEvent ev;
  ev.time_us = time_us;
  ev.loop_index = loop_index_;
  while (next_downlink_reset_us_ <= time_us) {
    ev.downlink_reset = true;
    downlink_next_ = 0;
    next_downlink_reset_us_ += timing_.downlink_period_us;
  }
  if (rc_flag_) {
    rc_active_ = rc_receiver_;
    rc_flag_ = false;
    ev.rc_updated = true;
  }
  const bool slot = conversions_done_ % kAdcCycleLength == 0;  // channel 8 was just read
  if (slot) {
    SlotInput& in = slot_in_;
    in.gyro_x = latest_[index_of(Input::gyro_x)];
    in.gyro_y = latest_[index_of(Input::gyro_y)];
    in.gyro_z = latest_[index_of(Input::gyro_z)];
    in.acc_x = latest_[index_of(Input::acc_x)];
    in.acc_y = latest_[index_of(Input::acc_y)];
    in.mag_x = wrap16(latest_[index_of(Input::mag_x)]);
    in.mag_y = wrap16(latest_[index_of(Input::mag_y)]);
    in.mag_z = wrap16(latest_[index_of(Input::mag_z)]);
    in.command.rc = rc_active_;
    in.command.yaw_setpoint_bam = yaw_setpoint_bam_;
    in.command.outer = outer_;
    if (nav_ != nullptr && nav_->active.valid) {  // the navigation task's command
      in.command.outer.setpoint_valid = true;
      in.command.outer.roll_setpoint_units = nav_->active.roll_setpoint_units;
      in.command.outer.pitch_setpoint_units = nav_->active.pitch_setpoint_units;
      in.command.outer.throttle_pwm = nav_->active.throttle_pwm;
    }
    flight_slot_step(params_, state_, in, slot_out_);
    if (nav_ != nullptr) {
      const uint16_t imu[6] = {latest_[index_of(Input::gyro_x)], latest_[index_of(Input::gyro_y)],
                               latest_[index_of(Input::gyro_z)], latest_[index_of(Input::acc_x)],
                               latest_[index_of(Input::acc_y)], latest_[index_of(Input::acc_z)]};
      uint16_t ir[6];
      for (int s = 0; s < 6; ++s) ir[s] = latest_[index_of(Input::channel_1) + s];  // IR X1 ... Z2
      if (navigator_slot(*nav_params_, *nav_, imu, ir, slot_out_.estimate.roll_units, slot_out_.estimate.pitch_units)) {
        ev.nav_stepped = navigator_background(*nav_params_, *nav_);
      }
    }
    for (int i = 0; i < 4; ++i) pwm_[i] = slot_out_.control.motor_pwm[i];
    ev.slot_ran = true;
  } else {
    // Two downlink addresses per non-slot iteration until all of Table 8-2 is sent.
    while (ev.downlink_count < 2 && downlink_next_ < kDownlinkAddressCount) {
      ev.downlink_address[ev.downlink_count] = downlink_next_;
      ev.downlink_value[ev.downlink_count] = downlink_word(downlink_next_);
      ++ev.downlink_count;
      ++downlink_next_;
    }
  }
  for (int i = 0; i < 4; ++i) ev.motor_pwm[i] = pwm_[i];
  ++loop_index_;
  event_ = ev;
}

uint16_t MainLoopModel::downlink_word(uint8_t address) const {
  // Table 8-2. IR sensors X1, X2, Y1, Y2, Z1, Z2 on ADC channels 1..6 (our wiring assumption).
  static const Input kMap[kDownlinkAddressCount] = {
      Input::acc_x,     Input::acc_y,     Input::acc_z,     Input::mag_x,      Input::mag_y,
      Input::mag_z,     Input::channel_1, Input::channel_2, Input::channel_3,  Input::channel_4,
      Input::channel_5, Input::channel_6, Input::gyro_x,    Input::gyro_y,     Input::gyro_z,
      Input::battery,   Input::rc_throttle, Input::rc_roll, Input::rc_pitch,   Input::rc_yaw,
  };
  return latest_[index_of(kMap[address])];
}

}  // namespace onboard
}  // namespace quadnav
