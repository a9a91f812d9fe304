// Model of the onboard main loop, thesis section 8-1, Figure 8-1 and Table 8-1, for a
// simulator to drive with integer microsecond time.
//
// The model owns the schedule; the simulator only answers "what does input X read at time t":
//   while (...) { Request r = loop.next_request();
//                 if (loop.provide(sensor_value(r.input, r.time_us))) use(loop.last_event()); }
// or run_main_loop_until() below. Scheduling numbers (docs/onboard.md, "Main loop"):
// - ADC at 16 MHz / 128 = 125 kHz, one conversion plus its interrupt = 13.65 ADC clocks
//   = 109.2 us (the Table 8-1 caption's 13.5 + 0.15); conversion k (0-based) completes at
//   start + floor((k + 1) * 546 / 5) us, so the schedule never drifts.
// - The 24 conversions of Table 8-1 repeat; every 6th conversion ends a main-loop iteration
//   (655.2 us, 1526.25 Hz); the iteration after channel 8 (every 4th, 2620.8 us, 381.56 Hz)
//   runs the filter and control slot; the other three send two downlink addresses each.
// - RC: a PPM frame (four channels) every 20000 us (~50 Hz); its values reach the controller at
//   the next slot, as the thesis's "six correct signals" flag does.
// - Magnetometer: one axis read over SPI every mag_axis_period_us (x, y, z in turn); the thesis
//   gives no rate, 4000 us per axis is our assumption.
// - Downlink reset: every 9920 us = 16 MHz / 1024 / 155 (100.8065 Hz), restarting at address 0.
#ifndef QUADNAV_ONBOARD_MAIN_LOOP_HPP
#define QUADNAV_ONBOARD_MAIN_LOOP_HPP

#include <stdint.h>

#include "quadnav/onboard/flight_slot.hpp"
#include "quadnav/onboard/navigator.hpp"

namespace quadnav {
namespace onboard {

// Everything the loop samples. ADC inputs take counts 0..1023 (values outside are clipped as
// the 10-bit converter would); magnetometer axes take int16 counts; RC channels take PPM ticks.
enum class Input : uint8_t {
  gyro_x, gyro_y, gyro_z, acc_x, acc_y, acc_z, battery,
  channel_1, channel_2, channel_3, channel_4, channel_5, channel_6, channel_7, channel_8,
  mag_x, mag_y, mag_z,
  rc_throttle, rc_roll, rc_pitch, rc_yaw,
};
constexpr int kInputCount = 22;

// Table 8-1: the ADC read order of one 381-Hz cycle (the caption's second "17" is 15).
constexpr int kAdcCycleLength = 24;
constexpr int kAdcPackLength = 6;
extern const Input kAdcReadOrder[kAdcCycleLength];

// Table 8-2: downlink addresses 0..19.
constexpr int kDownlinkAddressCount = 20;

struct MainLoopTiming {
  uint32_t adc_conversion_us_num{546};   // one conversion = num / den us = 109.2 us
  uint32_t adc_conversion_us_den{5};
  uint32_t rc_period_us{20000};          // ~50 Hz PPM frames
  uint32_t mag_axis_period_us{4000};     // one magnetometer axis (assumption)
  uint32_t downlink_period_us{9920};     // 100.8065 Hz downlink reset
};

struct Request {
  Input input{Input::gyro_x};
  uint64_t time_us{0};
};

// What one main-loop iteration did.
struct LoopEvent {
  uint64_t time_us{0};            // when the iteration ran (end of its 6th conversion)
  uint32_t loop_index{0};         // 0, 1, 2, ...; the slot runs when loop_index % 4 == 3
  bool slot_ran{false};           // filter and controller ran; last_slot() is new
  bool rc_updated{false};         // a new RC frame was taken over in this iteration
  bool downlink_reset{false};     // the 100.8065-Hz reset fell before this iteration
  uint8_t downlink_count{0};      // addresses sent in this iteration (0..2)
  uint8_t downlink_address[2]{0, 0};
  uint16_t downlink_value[2]{0, 0};  // raw 16-bit words of Table 8-2
  uint16_t motor_pwm[4]{0, 0, 0, 0};  // compare values applied from this iteration on
  bool nav_stepped{false};        // a navigation handover: navigator() has stepped its period
};

class MainLoopModel {
 public:
  MainLoopModel(const FlightParams& params, const MainLoopTiming& timing,
                uint64_t start_time_us = 0);

  // The next sample the loop takes, earliest first (RC and magnetometer before an ADC
  // conversion at the same microsecond).
  Request next_request() const;

  // The value of next_request(). Returns true when a main-loop iteration completed; then
  // last_event() describes it.
  bool provide(int32_t value);

  const LoopEvent& last_event() const { return event_; }
  const SlotOutput& last_slot() const { return slot_out_; }
  const SlotInput& last_slot_input() const { return slot_in_; }
  const FlightState& filter_state() const { return state_; }
  const FlightParams& params() const { return params_; }

  // Simulator hooks: the heading setpoint and the optional outer-loop inputs used from the next
  // slot on, and a reset of the filter state (e.g. to start from the truth).
  void set_yaw_setpoint_bam(int16_t psi_d) { yaw_setpoint_bam_ = psi_d; }
  void set_outer_loop(const OuterLoopInput& outer) { outer_ = outer; }
  void reset_filter(const FlightState& state) { state_ = state; }
  // The navigation task (navigator.hpp), run by the slot when attached (null: none, as the
  // thesis flew). The host model runs its background step right at the handover; its command
  // still waits for the next handover, as on the target. The caller owns both objects.
  void attach_navigator(const NavigatorParams* params, Navigator* navigator) {
    nav_params_ = params;
    nav_ = navigator;
  }
  const Navigator* navigator() const { return nav_; }

 private:
  uint64_t adc_time_us(uint64_t conversion) const;
  void run_iteration(uint64_t time_us);
  uint16_t downlink_word(uint8_t address) const;

  FlightParams params_;
  MainLoopTiming timing_;
  uint64_t start_us_;
  uint64_t conversions_done_{0};
  uint64_t next_rc_us_;
  uint64_t next_mag_us_;
  uint64_t next_downlink_reset_us_;
  uint8_t rc_channel_{0};   // 0..3 within the current frame
  uint8_t mag_axis_{0};     // 0..2
  uint32_t loop_index_{0};
  uint8_t downlink_next_{kDownlinkAddressCount};  // nothing to send before the first reset
  bool rc_flag_{false};
  uint16_t latest_[kInputCount]{};
  RcCommand rc_receiver_;   // frame being received
  RcCommand rc_active_;     // frame the controller uses
  int16_t yaw_setpoint_bam_{0};
  OuterLoopInput outer_;
  FlightState state_;
  SlotInput slot_in_;
  SlotOutput slot_out_;
  LoopEvent event_;
  uint16_t pwm_[4]{0, 0, 0, 0};
  const NavigatorParams* nav_params_{nullptr};
  Navigator* nav_{nullptr};
};

// Drives the model until the next request would be after end_time_us.
//   sample(Input, uint64_t time_us) -> int32_t value;  on_event(const LoopEvent&).
template <typename SampleFn, typename EventFn>
void run_main_loop_until(MainLoopModel& loop, uint64_t end_time_us, SampleFn&& sample,
                         EventFn&& on_event) {
  for (Request r = loop.next_request(); r.time_us <= end_time_us; r = loop.next_request()) {
    if (loop.provide(sample(r.input, r.time_us))) on_event(loop.last_event());
  }
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_MAIN_LOOP_HPP
