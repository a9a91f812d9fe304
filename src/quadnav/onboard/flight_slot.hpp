// The 381-Hz filtering and control slot of the main loop (section 8-1): both attitude
// filters (8-3..8-5), the magnetic yaw (8-6..8-9) and the controller with mixing (8-10..8-13).
// This is the function the ATmega2560 benchmark times as "one slot".
#ifndef QUADNAV_ONBOARD_FLIGHT_SLOT_HPP
#define QUADNAV_ONBOARD_FLIGHT_SLOT_HPP

#include <stdint.h>

#include "quadnav/onboard/attitude_filter.hpp"
#include "quadnav/onboard/controller.hpp"
#include "quadnav/onboard/status.hpp"
#include "quadnav/onboard/yaw.hpp"

namespace quadnav {
namespace onboard {

// ADC readings at rest and level (section 8-2: "corrected for the ADC bias using a static
// measurement"), in counts. The sensor axes are taken as body FRD: a count above zero means a
// positive FRD rate or specific force.
struct SensorZero {
  uint16_t gyro_x{512};
  uint16_t gyro_y{512};
  uint16_t gyro_z{512};
  uint16_t acc_x{512};
  uint16_t acc_y{512};
};

struct FlightParams {
  AttitudeAxisParams roll{roll_axis_params()};
  AttitudeAxisParams pitch{pitch_axis_params()};
  SensorZero zero;
  YawMode yaw_mode{YawMode::tilt_compensated};
  ControllerParams control;
};

struct FlightState {
  AttitudeAxisState roll;
  AttitudeAxisState pitch;
};

// Raw inputs of one slot: ADC counts (10-bit, 0..1023), magnetometer counts, RC ticks.
struct SlotInput {
  uint16_t gyro_x{512};
  uint16_t gyro_y{512};
  uint16_t gyro_z{512};
  uint16_t acc_x{512};
  uint16_t acc_y{512};
  int16_t mag_x{0};
  int16_t mag_y{0};
  int16_t mag_z{0};
  ControllerCommand command;  // RC frame, heading setpoint, optional outer-loop inputs
};

struct SlotOutput {
  AttitudeEstimate estimate;  // angles, heading and corrected rates of this slot
  ControllerOutput control;
};

ParamStatus flight_params_check(const FlightParams& params);

// Raw count minus its static zero, saturated to int16, as the signed input of the filters and
// the controller (16-bit unsigned arithmetic: cheaper on the AVR than a 32-bit difference).
inline int16_t counts_minus_zero(uint16_t raw, uint16_t zero) {
  if (raw >= zero) {
    const auto d = static_cast<uint16_t>(raw - zero);
    return static_cast<int16_t>(d > 32767u ? 32767u : d);
  }
  const auto d = static_cast<uint16_t>(zero - raw);
  return d >= 32768u ? int16_t{-32768} : static_cast<int16_t>(-static_cast<int16_t>(d));
}

void flight_slot_step(const FlightParams& params, FlightState& state, const SlotInput& input,
                      SlotOutput& output);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_FLIGHT_SLOT_HPP
