// The navigation task of the flight computer (issue 16 items 3 and 4): the navigation filter
// (nav_filter.hpp) and the position control (position_control.hpp) every `step_slots` slots, and
// its handover with the 381-Hz slot, as docs/onboard.md "Schedule" designs it:
//   - foreground (the slot, integer only): each slot sums the IMU counts, every ir_push_slots-th
//     slot pushes the six IR channels, each complete magnetometer triad is pushed where it is read
//     (navigator_mag); at every step_slots-th slot the accumulator and the slot filter's angles are
//     handed over to the background and the accumulator restarts, and the command the background
//     finished since the last handover takes effect (from the next slot on, held until the next
//     handover);
//   - background (the main loop, float): navigator_background() runs the filter step and the
//     position control on what was handed over, and leaves the command for the next handover.
// So a command computed from the sensors up to t acts from t + T to t + 2 T (T = step_slots
// slots), whatever the step's own duration below T (position_control.hpp's lead predicts over it).
#ifndef QUADNAV_ONBOARD_NAVIGATOR_HPP
#define QUADNAV_ONBOARD_NAVIGATOR_HPP

#include <stdint.h>

#include "quadnav/onboard/nav_accumulator.hpp"
#include "quadnav/onboard/nav_filter.hpp"
#include "quadnav/onboard/position_control.hpp"

namespace quadnav {
namespace onboard {

struct NavigatorParams {
  NavParams nav;
  PositionControlParams control;
  uint8_t step_slots{37};     // 10.31 Hz: the highest rate within 85 % of the CPU (docs/onboard.md)
  uint8_t ir_push_slots{5};   // 76.3 Hz, the Sharp sensors' ~70-Hz update (a reading counts once)
  uint8_t ir_present{0x3F};   // bit s: IR sensor s (X1, X2, Y1, Y2, Z1, Z2) is fitted
  // Raw ADC counts at zero rate and zero specific force, gyro x y z then accelerometer x y z
  // (the slot's SensorZero has no z accelerometer: its zero is the level static mean plus g).
  uint16_t zero[6]{512, 512, 512, 512, 512, 512};
};

struct Navigator {
  NavAccumulator acc;        // foreground: the current period
  NavAccumulator handed;     // the last period, for the background
  int16_t handed_roll_units{0};
  int16_t handed_pitch_units{0};
  bool handed_ready{false};  // set by the foreground at a handover, cleared by the background
  uint8_t slot_in_period{0};
  uint8_t slot_in_ir{0};
  NavState state;            // the estimate at the end of the last period stepped
  PositionControlState control;
  PositionReference reference;  // the uplink: where to be at the handover after next + lead
  PositionCommand next;         // finished by the background, taken at the next handover
  PositionCommand active;       // in effect
  uint32_t steps{0};
  uint16_t overruns{0};         // handovers that found the last period not yet stepped
};

void navigator_init(Navigator& n, const NavNominal& x0, const float P0_upper[kNavPSize]);

// Foreground, once a slot, after the slot's filters (their angles are handed over): raw the six
// IMU ADC readings (gyro x y z, accelerometer x y z), ir the six IR channels (0: nothing seen).
// Returns true at a handover.
inline bool navigator_slot(const NavigatorParams& prm, Navigator& n, const uint16_t raw[6], const uint16_t ir[6],
                           int16_t roll_units, int16_t pitch_units) {
  nav_accumulate_adc(n.acc, raw, prm.zero);
  if (++n.slot_in_ir >= prm.ir_push_slots) {
    n.slot_in_ir = 0;
    for (uint8_t s = 0; s < 6; ++s) {
      if (prm.ir_present & (1u << s)) nav_accumulate_ir(n.acc, s, ir[s]);
    }
  }
  if (++n.slot_in_period < prm.step_slots) return false;
  n.slot_in_period = 0;
  if (n.handed_ready) ++n.overruns;  // the background did not take the last one: it is replaced
  n.handed = n.acc;
  n.handed_roll_units = roll_units;
  n.handed_pitch_units = pitch_units;
  n.handed_ready = true;
  nav_accumulator_reset(n.acc);
  n.active = n.next;
  return true;
}

// Foreground, when a complete magnetometer triad (counts) has been read.
inline void navigator_mag(Navigator& n, const int16_t mag[3]) { nav_accumulate_mag(n.acc, mag); }

// Background: steps the filter and the position control on the handed-over period, if any.
// Returns true if it stepped.
bool navigator_background(const NavigatorParams& prm, Navigator& n);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_NAVIGATOR_HPP
