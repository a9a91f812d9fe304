// The navigation-filter benchmark of scripts/avr-bench (issue 16 item 5). One source, built
// twice, as bench_main.cpp:
// - for the ATmega2560 (avr-g++ -Os, soft float, run in simavr): every call is timed with a
//   32-bit cycle count (Timer1 at clk/1 plus its overflows, counted by an interrupt that costs
//   ~25 cycles per 65536);
// - for the host (g++, float): the same outputs, no cycles.
// scripts/avr-bench compares the "N" lines of both within the tolerance of docs/onboard.md.
//
// Input: nav_bench_input.inc (firmware/make_nav_bench_input.py), one record per navigation step
// of the simulated default flight: the gyro and accelerometer counts summed over the step's
// 381-Hz slots, the latest magnetometer reading and the IR readings of the step (ADC counts,
// 0 = none) with their ages, pushed into a NavAccumulator as the main loop would.
//
// Per record: "N <index> <p v ba q bg: 16 floats>", "V <index> <the 15 variances>" (float bits
// in hex) and on the AVR "T <index> <cycles: predict, magnetometer (its 3 axes as 2 scalar
// updates), IR X1..Z2 (0 if absent), inject, position control, whole step>". Before them "A <cycles of nav_accumulate, max over 64 slots>"
// and "S <sizeof NavState> <sizeof NavParams> <sizeof NavAccumulator> <sizeof the position control's
// params, state, reference and two commands>"; after them, on the AVR,
// "K <bytes of stack used>" (the stack painted at start).
#include <stdint.h>

#include "quadnav/onboard/nav_accumulator.hpp"
#include "quadnav/onboard/nav_filter.hpp"
#include "quadnav/onboard/position_control.hpp"
#include "quadnav/onboard/rom.hpp"

#include "bench_io.hpp"
#include "nav_bench_input.inc"

namespace {

using namespace quadnav::onboard;
using namespace bench_io;

#if defined(__AVR__)
volatile uint16_t g_overflows = 0;
uint32_t cycles32() {
  const uint8_t sreg = SREG;
  cli();
  uint16_t lo = TCNT1;
  uint16_t hi = g_overflows;
  if ((TIFR1 & (1u << TOV1)) != 0 && lo < 0x8000u) ++hi;  // overflow not yet serviced
  SREG = sreg;
  return (static_cast<uint32_t>(hi) << 16) | lo;
}
void cycles32_init() {
  TIMSK1 = static_cast<uint8_t>(1u << TOIE1);
  sei();
}
#else
uint32_t cycles32() { return 0; }
void cycles32_init() {}
#endif

uint32_t g_overhead = 0;
uint32_t elapsed(uint32_t start) { return cycles32() - start - g_overhead; }

void out_u32_dec(uint32_t v) {
  char digits[10];
  uint8_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v != 0);
  out_char(' ');
  while (n != 0) out_char(digits[--n]);
}

void out_float(float f) {
  union {
    float f;
    uint32_t u;
  } v;
  v.f = f;
  out_hex(v.u, 8);
}

uint32_t read_u32(const uint16_t* r) {
  return static_cast<uint32_t>(rom_read_u16(r)) | (static_cast<uint32_t>(rom_read_u16(r + 1)) << 16);
}

// Record i: 6 x int32 (gyro, acc sums, low word first), slots, mag x y z (int16), IR counts x 6,
// the ages of the mag and IR readings [ms]: one reading of each, pushed into the accumulator at
// the slot of its age (as the main loop would), so that the step takes them through
// nav_measurements_from_counts().
void read_record(uint16_t i, NavAccumulator& acc) {
  const uint16_t* r = kNavBenchInput + static_cast<uint32_t>(i) * kNavRecordWords;
  nav_accumulator_reset(acc);
  for (uint8_t k = 0; k < 3; ++k) {
    acc.gyro_counts[k] = static_cast<int32_t>(read_u32(r + 2 * k));
    acc.acc_counts[k] = static_cast<int32_t>(read_u32(r + 6 + 2 * k));
  }
  const uint16_t slots = rom_read_u16(r + 12);
  const auto slot_of_age = [slots](uint16_t age_ms) {
    const uint16_t ago = static_cast<uint16_t>((static_cast<uint32_t>(age_ms) * 10000u + 13104u) / 26208u);
    return static_cast<uint16_t>(ago >= slots ? 0 : slots - ago);
  };
  int16_t mag[3];
  for (uint8_t k = 0; k < 3; ++k) mag[k] = static_cast<int16_t>(rom_read_u16(r + 13 + k));
  acc.slots = slot_of_age(rom_read_u16(r + 22));
  nav_accumulate_mag(acc, mag);
  for (uint8_t k = 0; k < 6; ++k) {
    acc.slots = slot_of_age(rom_read_u16(r + 23 + k));
    nav_accumulate_ir(acc, k, rom_read_u16(r + 16 + k));
  }
  acc.slots = slots;
}

#if defined(__AVR__)
extern "C" char __heap_start;  // end of .data + .bss (avr-libc linker script)
constexpr uint8_t kPaint = 0xA5;
void paint_stack() {
  char marker;
  for (char* p = &__heap_start; p < &marker - 64; ++p) *p = static_cast<char>(kPaint);
}
uint16_t stack_used() {
  const char* p = &__heap_start;
  while (static_cast<uint8_t>(*p) == kPaint) ++p;
  return static_cast<uint16_t>(RAMEND + 1 - reinterpret_cast<uintptr_t>(p));
}
#endif

}  // namespace

#if defined(__AVR__)
ISR(TIMER1_OVF_vect) { g_overflows = static_cast<uint16_t>(g_overflows + 1); }
#endif

NavState g_state;    // caller-owned: the firmware's static RAM
NavParams g_params;  // (the onboard code itself has none)
float g_P0[kNavPSize];
PositionControlParams g_control;  // defaults (hover PWM 128): the cycles do not depend on them
PositionControlState g_control_state;
PositionCommand g_command;

int main() {
#if defined(__AVR__)
  paint_stack();
#endif
  platform_init();
  cycles32_init();
  {
    const uint32_t a = cycles32();
    g_overhead = cycles32() - a;
  }
  out_char('S');
  out_u32_dec(sizeof(NavState));
  out_u32_dec(sizeof(NavParams));
  out_u32_dec(sizeof(NavAccumulator));
  out_u32_dec(sizeof(PositionControlParams) + sizeof(PositionControlState) + sizeof(PositionReference) +
              2 * sizeof(PositionCommand));
  out_char('\n');

  // The slot's share: nav_accumulate on 64 slots of varying counts.
  {
    NavAccumulator acc;
    uint32_t worst = 0;
    for (uint8_t k = 0; k < 64; ++k) {
      const int16_t g[3] = {static_cast<int16_t>(k * 16 - 512), static_cast<int16_t>(511 - k), static_cast<int16_t>(k)};
      const int16_t a[3] = {static_cast<int16_t>(-k), static_cast<int16_t>(k * 8), static_cast<int16_t>(-100 - k)};
      const uint32_t t0 = cycles32();
      nav_accumulate(acc, g, a);
      const uint32_t c = elapsed(t0);
      if (c > worst) worst = c;
    }
    out_char('A');
    out_u32_dec(worst);
    out_u32_dec(static_cast<uint32_t>(acc.gyro_counts[0]));
    out_char('\n');
  }

  NavNominal x0;
  for (uint8_t k = 0; k < 3; ++k) {
    x0.p[k] = kNavInitP[k];
    x0.v[k] = kNavInitV[k];
  }
  for (uint8_t k = 0; k < 4; ++k) x0.q[k] = kNavInitQ[k];
  nav_diagonal_covariance(kNavInitSigma, g_P0);
  nav_init(g_state, x0, g_P0);

  for (uint16_t i = 0; i < kNavRecordCount; ++i) {
    NavAccumulator acc;
    read_record(i, acc);
    uint32_t cyc[11] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    uint32_t t0 = cycles32();
    const NavImu imu = nav_imu_from_counts(g_params, acc);
    NavMeasurements m;
    nav_measurements_from_counts(g_params, acc, m);
    nav_predict(g_state, g_params, imu);
    cyc[0] = elapsed(t0);
    t0 = cycles32();
    if (m.mag_count != 0) nav_update_mag(g_state, g_params, m.mag, m.mag_count, m.mag_age_s);
    cyc[1] = elapsed(t0);
    for (uint8_t k = 0; k < 6; ++k) {
      if (m.ir_count[k] == 0) continue;
      t0 = cycles32();
      nav_update_ir(g_state, g_params, k, m.ir_m[k], m.ir_count[k], m.ir_age_s[k]);
      cyc[2 + k] = elapsed(t0);
    }
    t0 = cycles32();
    nav_inject(g_state);
    cyc[8] = elapsed(t0);
    // The position control of the step (position_control.hpp): to hold the first position.
    PositionReference ref;
    for (uint8_t k = 0; k < 3; ++k) ref.p[k] = kNavInitP[k];
    ref.valid = true;
    t0 = cycles32();
    position_control_step(g_control, g_control_state, g_state.x, g_state.R, ref, imu.dt_s, 0, 0, g_command);
    cyc[9] = elapsed(t0);
    for (uint8_t k = 0; k < 10; ++k) cyc[10] += cyc[k];

    out_char('N');
    out_u16(i);
    const NavNominal& x = g_state.x;
    for (uint8_t k = 0; k < 3; ++k) out_float(x.p[k]);
    for (uint8_t k = 0; k < 3; ++k) out_float(x.v[k]);
    for (uint8_t k = 0; k < 3; ++k) out_float(x.ba[k]);
    for (uint8_t k = 0; k < 4; ++k) out_float(x.q[k]);
    for (uint8_t k = 0; k < 3; ++k) out_float(x.bg[k]);
    out_char('\n');
    out_char('V');  // a line of its own: simavr breaks UART lines at 256 characters
    out_u16(i);
    for (uint8_t k = 0; k < kNavStates; ++k) out_float(g_state.P[nav_pidx(k, k)]);
    out_char('\n');
#if defined(__AVR__)
    out_char('T');
    out_u16(i);
    for (uint8_t k = 0; k < 11; ++k) out_u32_dec(cyc[k]);
    out_char('\n');
#endif
  }
#if defined(__AVR__)
  out_char('K');
  out_u32_dec(stack_used());
  out_char('\n');
#endif
  platform_halt();
  return 0;
}
