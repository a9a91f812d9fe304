// The onboard benchmark of scripts/avr-bench. One source, built twice:
// - for the ATmega2560 (avr-g++ -Os, run in simavr): every call is timed with Timer1 at clk/1
//   and the cycle counts are printed with the outputs over UART0;
// - for the host (g++): the same outputs, no cycles.
// scripts/avr-bench checks that both print the same "O" lines bit for bit.
//
// Input: the recorded sequence of bench_input.inc (real IMU motion in ADC counts), then
// kStressRecords generated records (xorshift32: full-range and rail values, the other yaw
// and control modes with the optional outer loops in the second half), so that the comparison
// covers the saturation paths and every branch.
//
// Per record: "O <index> <outputs in hex>" and, on the AVR, "C <index> <configuration>
// <cycles, decimal>" with the cycles of: one filter step (roll), tilt-compensated yaw,
// small-angle yaw, one controller step with mixing, the whole 381-Hz slot (both filters,
// yaw, controller, mixing), the navigation filter's share of the slot (nav_accumulator.hpp: the
// IMU counts summed) and its share of the other main-loop iterations (a magnetometer and six IR
// readings pushed); every 36 slots "A <index> <the sums>". Configuration 0 is the
// thesis's, 1 has every option on.
//
// The downlink (telemetry/downlink_encoder.hpp, 8-1, Table 8-2): per record one pair of frames
// (the work of one main-loop iteration without the slot; pair i % 10) of a pack made from the
// record, in the thesis format and with the CRC-7 check byte: "D <index> <pair> <checked pair>"
// in hex, and every 10th record the whole checked pack "P <index> <80 bytes>"; on the AVR
// "E <index> <cycles: pair, checked pair, pack, checked pack>".
#include <stdint.h>

#include "quadnav/onboard/flight_slot.hpp"
#include "quadnav/onboard/nav_accumulator.hpp"
#include "quadnav/onboard/rom.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

#include "bench_input.inc"
#include "bench_io.hpp"

namespace {

using namespace quadnav::onboard;
using namespace bench_io;

constexpr uint16_t kStressRecords = 1000;

uint32_t g_rng = 2463534242u;
uint32_t next_random() {  // xorshift32
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 17;
  g_rng ^= g_rng << 5;
  return g_rng;
}
uint16_t random_below(uint16_t n) { return static_cast<uint16_t>(next_random() % n); }
int16_t random_i16() { return static_cast<int16_t>(static_cast<uint16_t>(next_random())); }

// A stress record: mode 0 uniform over the ADC and int16 ranges, 1 rails, 2 small values.
// The optional outer loops are fed only in the "all options" half.
void stress_input(uint16_t i, bool options, SlotInput& in) {
  const uint8_t mode = static_cast<uint8_t>(i % 3);
  auto adc = [mode]() -> uint16_t {
    if (mode == 1) return (next_random() & 1u) ? uint16_t{1023} : uint16_t{0};
    if (mode == 2) return static_cast<uint16_t>(508 + random_below(9));
    return random_below(1024);
  };
  auto mag = [mode]() -> int16_t {
    if (mode == 1) return (next_random() & 1u) ? int16_t{32767} : int16_t{-32768};
    if (mode == 2) return static_cast<int16_t>(static_cast<int16_t>(random_below(7)) - 3);
    return random_i16();
  };
  in.gyro_x = adc();
  in.gyro_y = adc();
  in.gyro_z = adc();
  in.acc_x = adc();
  in.acc_y = adc();
  in.mag_x = mag();
  in.mag_y = mag();
  in.mag_z = mag();
  in.command.rc.throttle_ticks = mode == 1 ? ((next_random() & 1u) ? uint16_t{65535} : uint16_t{0})
                                   : static_cast<uint16_t>(next_random());
  in.command.rc.roll_ticks = static_cast<uint16_t>(next_random());
  in.command.rc.pitch_ticks = static_cast<uint16_t>(next_random());
  in.command.rc.yaw_ticks = static_cast<uint16_t>(next_random());
  in.command.yaw_setpoint_bam = random_i16();
  in.command.outer.height_valid = options;
  in.command.outer.position_valid = options;
  in.command.outer.z_mm = random_i16();
  in.command.outer.z_setpoint_mm = random_i16();
  in.command.outer.z_rate_mm_s = random_i16();
  in.command.outer.x_mm = random_i16();
  in.command.outer.x_setpoint_mm = random_i16();
  in.command.outer.x_rate_mm_s = random_i16();
  in.command.outer.y_mm = random_i16();
  in.command.outer.y_setpoint_mm = random_i16();
  in.command.outer.y_rate_mm_s = random_i16();
}

void recorded_input(uint16_t i, SlotInput& in) {
  const uint16_t* r = kBenchInput + static_cast<uint32_t>(i) * kRecordWords;
  in.gyro_x = rom_read_u16(r + 0);
  in.gyro_y = rom_read_u16(r + 1);
  in.gyro_z = rom_read_u16(r + 2);
  in.acc_x = rom_read_u16(r + 3);
  in.acc_y = rom_read_u16(r + 4);
  in.mag_x = static_cast<int16_t>(rom_read_u16(r + 6));
  in.mag_y = static_cast<int16_t>(rom_read_u16(r + 7));
  in.mag_z = static_cast<int16_t>(rom_read_u16(r + 8));
  in.command.rc.throttle_ticks = rom_read_u16(r + 9);
  in.command.rc.roll_ticks = rom_read_u16(r + 10);
  in.command.rc.pitch_ticks = rom_read_u16(r + 11);
  in.command.rc.yaw_ticks = rom_read_u16(r + 12);
}

// The pack a record's downlink would carry: the slot's own inputs where it has them, the other
// addresses (acc_z, IR, battery) from a second xorshift stream, so that the slot's stress
// sequence is unchanged. Every third record of the stress half puts each address on a rail.
uint32_t g_downlink_rng = 88675123u;
uint16_t downlink_random() {
  g_downlink_rng ^= g_downlink_rng << 13;
  g_downlink_rng ^= g_downlink_rng >> 17;
  g_downlink_rng ^= g_downlink_rng << 5;
  return static_cast<uint16_t>(g_downlink_rng >> 8);
}
void downlink_values(uint16_t i, bool stress, const SlotInput& in, int32_t values[quadnav::telemetry::kAddressCount]) {
  using namespace quadnav::telemetry;
  for (uint8_t a = 0; a < kAddressCount; ++a) {
    const DataFormat f = address_format(a);
    const uint16_t r = downlink_random();
    if (stress && i % 3 == 1) {
      values[a] = (r & 1u) != 0 ? format_max(f) : format_min(f);
    } else if (f == DataFormat::kUnsigned10) {
      values[a] = static_cast<int32_t>(r & 0x3FFu);
    } else if (f == DataFormat::kSigned16) {
      values[a] = static_cast<int32_t>(static_cast<int16_t>(r));
    } else {
      values[a] = static_cast<int32_t>(r);
    }
  }
  if (stress && i % 3 == 1) return;
  values[kAccX] = in.acc_x;
  values[kAccY] = in.acc_y;
  values[kMagX] = in.mag_x;
  values[kMagY] = in.mag_y;
  values[kMagZ] = in.mag_z;
  values[kGyroX] = in.gyro_x;
  values[kGyroY] = in.gyro_y;
  values[kGyroZ] = in.gyro_z;
  values[kRcThrottle] = in.command.rc.throttle_ticks;
  values[kRcRoll] = in.command.rc.roll_ticks;
  values[kRcPitch] = in.command.rc.pitch_ticks;
  values[kRcYaw] = in.command.rc.yaw_ticks;
}

FlightParams g_params;
FlightParams g_stress_params;
FlightState g_state;
NavAccumulator g_nav_acc;
constexpr uint16_t kNavSlots = 36;  // slots per navigation step (docs/onboard.md)

// The slot's share of the navigation filter, one call as the slot would make it: the IMU counts
// minus their zeros summed.
__attribute__((noinline)) void nav_slot_share(const uint16_t raw[6], const uint16_t zero[6]) {
  nav_accumulate_adc(g_nav_acc, raw, zero);
}

// Outside the slot, where the main loop reads them (Table 8-1): a magnetometer reading and a new
// reading of every IR sensor pushed (the worst case: all in one main-loop iteration).
__attribute__((noinline)) void nav_reading_pushes(const SlotInput& in, const uint16_t ir[6]) {
  const int16_t m[3] = {in.mag_x, in.mag_y, in.mag_z};
  nav_accumulate_mag(g_nav_acc, m);
  for (uint8_t k = 0; k < 6; ++k) nav_accumulate_ir(g_nav_acc, k, ir[k]);
}

}  // namespace

int main() {
  platform_init();
  g_stress_params.yaw_mode = YawMode::small_angle;
  g_stress_params.control.mode = ControlMode::rate_only;
  g_stress_params.control.gains.height_q8 = 900;
  g_stress_params.control.gains.climb_rate_q8 = -700;
  g_stress_params.control.gains.position_x_q8 = 32767;
  g_stress_params.control.gains.velocity_x_q8 = -32768;
  g_stress_params.control.gains.position_y_q8 = -20000;
  g_stress_params.control.gains.velocity_y_q8 = 12345;
  g_stress_params.control.pwm_min = 10;
  g_stress_params.control.pwm_max = 1000;

  // Cost of the two timer reads around a call, subtracted from every measurement.
  const uint16_t read_a = cycles_now();
  const uint16_t read_b = cycles_now();
  const uint16_t overhead = static_cast<uint16_t>(read_b - read_a);
  SlotOutput out;
#if defined(__AVR__)
  // Sizes of the caller-owned structs on the target, bytes.
  out_char('S');
  out_dec(sizeof(FlightParams));
  out_dec(sizeof(FlightState));
  out_dec(sizeof(SlotInput));
  out_dec(sizeof(SlotOutput));
  out_char('\n');
#endif
  const uint16_t total = static_cast<uint16_t>(kRecordCount + kStressRecords);
  for (uint16_t i = 0; i < total; ++i) {
    SlotInput in;
    const bool stress = i >= kRecordCount;
    // Configuration 0: as flown (Table 8-3, rate + angle, tilt-compensated yaw, no outer
    // loops). Configuration 1, the second half of the stress records: every option on.
    const bool options = stress && i >= kRecordCount + kStressRecords / 2;
    if (stress) {
      stress_input(static_cast<uint16_t>(i - kRecordCount), options, in);
    } else {
      recorded_input(i, in);
    }
    const FlightParams& prm = options ? g_stress_params : g_params;

    // The parts, each on copies so the state advances once, in the slot below.
    const int16_t p = counts_minus_zero(in.gyro_x, prm.zero.gyro_x);
    const int16_t ay = counts_minus_zero(in.acc_y, prm.zero.acc_y);
    AttitudeAxisState roll_copy = g_state.roll;
    uint16_t t0 = cycles_now();
    attitude_axis_step(prm.roll, roll_copy, p, ay);
    const uint16_t c_filter = static_cast<uint16_t>(cycles_now() - t0 - overhead);

    const int16_t roll_bam = attitude_units_to_bam(prm.roll, attitude_angle_units(g_state.roll));
    const int16_t pitch_bam =
        attitude_units_to_bam(prm.pitch, attitude_angle_units(g_state.pitch));
    t0 = cycles_now();
    const int16_t yaw_tilt = yaw_tilt_compensated_bam(in.mag_x, in.mag_y, in.mag_z, roll_bam,
                                                      pitch_bam);
    const uint16_t c_yaw = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    t0 = cycles_now();
    const int16_t yaw_small = yaw_small_angle_bam(in.mag_x, in.mag_y);
    const uint16_t c_yaw_small = static_cast<uint16_t>(cycles_now() - t0 - overhead);

    ControllerOutput ctrl_out;
    t0 = cycles_now();
    controller_step(prm.control, in.command, out.estimate, ctrl_out);
    const uint16_t c_ctrl = static_cast<uint16_t>(cycles_now() - t0 - overhead);

    t0 = cycles_now();
    flight_slot_step(prm, g_state, in, out);
    const uint16_t c_slot = static_cast<uint16_t>(cycles_now() - t0 - overhead);

    // The navigation filter's share of the slot (nav_accumulator.hpp), as one call the way the
    // slot would make it. acc_z is not a slot input: the record's word 5, or a value derived from
    // acc_x; IR counts from the downlink stream's second generator.
    const uint16_t acc_z = stress ? static_cast<uint16_t>((in.acc_x ^ 0x155u) & 0x3FFu)
                                  : rom_read_u16(kBenchInput + static_cast<uint32_t>(i) * kRecordWords + 5);
    uint16_t ir[6];
    for (uint8_t k = 0; k < 6; ++k) ir[k] = static_cast<uint16_t>(downlink_random() & 0x3FFu);
    const uint16_t raw[6] = {in.gyro_x, in.gyro_y, in.gyro_z, in.acc_x, in.acc_y, acc_z};
    const uint16_t zero[6] = {prm.zero.gyro_x, prm.zero.gyro_y, prm.zero.gyro_z, prm.zero.acc_x, prm.zero.acc_y, 512};
    t0 = cycles_now();
    nav_slot_share(raw, zero);
    const uint16_t c_acc = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    t0 = cycles_now();
    nav_reading_pushes(in, ir);
    const uint16_t c_push = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    if (g_nav_acc.slots == kNavSlots) {
      out_char('A');
      out_u16(i);
      for (uint8_t k = 0; k < 3; ++k) out_i32(g_nav_acc.gyro_counts[k]);
      for (uint8_t k = 0; k < 3; ++k) out_i32(g_nav_acc.acc_counts[k]);
      for (uint8_t k = 0; k < 3; ++k) out_i32(g_nav_acc.mag_counts[k]);
      for (uint8_t k = 0; k < 6; ++k) out_i32(g_nav_acc.ir_counts[k]);
      out_u16(g_nav_acc.mag_slot_sum);
      out_u16(g_nav_acc.ir_slot_sum[5]);
      out_char('\n');
      nav_accumulator_reset(g_nav_acc);
    }

    out_char('O');
    out_u16(i);
    for (uint8_t m = 0; m < 4; ++m) out_u16(out.control.motor_pwm[m]);
    out_i32(g_state.roll.angle_q8);
    out_i32(g_state.pitch.angle_q8);
    out_i32(g_state.roll.bias_q24);
    out_i32(g_state.pitch.bias_q24);
    out_i16(out.estimate.yaw_bam);
    out_i16(out.control.u_throttle);
    out_i16(out.control.u_roll);
    out_i16(out.control.u_pitch);
    out_i16(out.control.u_yaw);
    out_i32(roll_copy.angle_q8);
    out_i32(roll_copy.bias_q24);
    out_i16(yaw_tilt);
    out_i16(yaw_small);
    for (uint8_t m = 0; m < 4; ++m) out_u16(ctrl_out.motor_pwm[m]);
    out_char('\n');

    // The downlink: one pair in each format, and the whole pack.
    using quadnav::telemetry::DownlinkCheck;
    int32_t values[quadnav::telemetry::kAddressCount];
    downlink_values(i, stress, in, values);
    const uint8_t first_slot = static_cast<uint8_t>(2u * (i % 10u));
    uint8_t pair[2 * quadnav::telemetry::kFrameBytes];
    uint8_t pair_checked[2 * quadnav::telemetry::kMaxFrameBytes];
    uint8_t pack[quadnav::telemetry::kPackBytes];
    uint8_t pack_checked[quadnav::telemetry::kMaxPackBytes];
    t0 = cycles_now();
    const uint8_t n_pair = quadnav::telemetry::encode_pair(values, first_slot, DownlinkCheck::kNone, pair);
    const uint16_t c_pair = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    t0 = cycles_now();
    const uint8_t n_checked = quadnav::telemetry::encode_pair(values, first_slot, DownlinkCheck::kCrc7, pair_checked);
    const uint16_t c_pair_checked = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    t0 = cycles_now();
    (void)quadnav::telemetry::encode_pack(values, DownlinkCheck::kNone, pack);
    const uint16_t c_pack = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    t0 = cycles_now();
    (void)quadnav::telemetry::encode_pack(values, DownlinkCheck::kCrc7, pack_checked);
    const uint16_t c_pack_checked = static_cast<uint16_t>(cycles_now() - t0 - overhead);
    out_char('D');
    out_u16(i);
    for (uint8_t b = 0; b < n_pair; ++b) out_hex(pair[b], 2);
    out_char(' ');
    out_char('|');
    for (uint8_t b = 0; b < n_checked; ++b) out_hex(pair_checked[b], 2);
    out_char('\n');
    if (i % 10u == 0) {
      out_char('P');
      out_u16(i);
      for (uint8_t b = 0; b < quadnav::telemetry::kMaxPackBytes; ++b) out_hex(pack_checked[b], 2);
      out_char('\n');
    }
#if defined(__AVR__)
    out_char('E');
    out_u16(i);
    out_dec(c_pair);
    out_dec(c_pair_checked);
    out_dec(c_pack);
    out_dec(c_pack_checked);
    out_char('\n');
#else
    (void)c_pair;
    (void)c_pair_checked;
    (void)c_pack;
    (void)c_pack_checked;
#endif
#if defined(__AVR__)
    out_char('C');
    out_u16(i);
    out_dec(options ? 1u : 0u);
    out_dec(c_filter);
    out_dec(c_yaw);
    out_dec(c_yaw_small);
    out_dec(c_ctrl);
    out_dec(c_slot);
    out_dec(c_acc);
    out_dec(c_push);
    out_char('\n');
#else
    (void)c_acc;
    (void)c_push;
    (void)c_filter;
    (void)c_yaw;
    (void)c_yaw_small;
    (void)c_ctrl;
    (void)c_slot;
#endif
  }
  platform_halt();
  return 0;
}
