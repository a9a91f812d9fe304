// Four ways to compute a frame's CRC-7 check byte on the ATmega2560, timed by scripts/avr-bench
// (docs/telemetry.md, "The checked downlink"): why frame_check() is the table-free column form.
//   0 frame_check(): per 7-bit symbol, seven conditional XORs of constant columns (the encoder's)
//   1 bit at a time: per symbol, the symbol added to the register and seven shift steps
//   2 a 16-entry nibble table in flash, a 4-bit and a 3-bit step per symbol
//   3 a 128-entry table in flash, one lookup per symbol (the register is as wide as the symbol)
// Each is checked against frame_check() on 4096 payloads on the target; the host tests check
// frame_check() itself on all 2^21 (tests/telemetry/check_test.cpp). Output over UART0:
//   "V <variant> <max cycles a frame> <flash bytes of its table> <mismatches>"
#include <stdint.h>

#include <avr/pgmspace.h>

#include "bench_io.hpp"
#include "quadnav/telemetry/downlink_encoder.hpp"

namespace {

using namespace bench_io;
using quadnav::telemetry::crc7_bits;
using quadnav::telemetry::frame_check;

struct Table16 {
  uint8_t v[16];
  constexpr Table16() : v() {
    for (uint8_t n = 0; n < 16; ++n) v[n] = crc7_bits(n, 0, 7);  // n(x) x^7 mod g
  }
};
struct Table128 {
  uint8_t v[128];
  constexpr Table128() : v() {
    for (uint8_t n = 0; n < 128; ++n) v[n] = crc7_bits(n, 0, 7);
  }
};
constexpr Table16 kTable16 PROGMEM{};
constexpr Table128 kTable128 PROGMEM{};

__attribute__((noinline)) uint8_t crc_columns(uint8_t h, uint8_t d1, uint8_t d2) { return frame_check(h, d1, d2); }

inline uint8_t bitwise_symbol(uint8_t crc, uint8_t symbol) {
  crc = static_cast<uint8_t>(crc ^ symbol);
  for (uint8_t i = 0; i < 7; ++i) {
    crc = (crc & 0x40) != 0 ? static_cast<uint8_t>(static_cast<uint8_t>(crc << 1) ^ (0x80 | quadnav::telemetry::kCrc7Poly))
                            : static_cast<uint8_t>(crc << 1);
  }
  return crc;
}
__attribute__((noinline)) uint8_t crc_bitwise(uint8_t h, uint8_t d1, uint8_t d2) {
  return bitwise_symbol(bitwise_symbol(bitwise_symbol(0, static_cast<uint8_t>(h & 0x7F)), d1), d2);
}

inline uint8_t nibble_symbol(uint8_t crc, uint8_t symbol) {
  crc = static_cast<uint8_t>(crc ^ symbol);
  crc = static_cast<uint8_t>(static_cast<uint8_t>((crc << 4) & 0x7F) ^ pgm_read_byte(&kTable16.v[crc >> 3]));
  return static_cast<uint8_t>(static_cast<uint8_t>((crc << 3) & 0x7F) ^ pgm_read_byte(&kTable16.v[crc >> 4]));
}
__attribute__((noinline)) uint8_t crc_table16(uint8_t h, uint8_t d1, uint8_t d2) {
  return nibble_symbol(nibble_symbol(nibble_symbol(0, static_cast<uint8_t>(h & 0x7F)), d1), d2);
}

__attribute__((noinline)) uint8_t crc_table128(uint8_t h, uint8_t d1, uint8_t d2) {
  const uint8_t c = pgm_read_byte(&kTable128.v[h & 0x7F]);
  const uint8_t c2 = pgm_read_byte(&kTable128.v[c ^ d1]);
  return pgm_read_byte(&kTable128.v[c2 ^ d2]);
}

volatile uint8_t g_sink;

}  // namespace

int main() {
  platform_init();
  const uint16_t a = cycles_now();
  const uint16_t b = cycles_now();
  const uint16_t overhead = static_cast<uint16_t>(b - a);
  typedef uint8_t (*Crc)(uint8_t, uint8_t, uint8_t);
  const Crc variants[4] = {crc_columns, crc_bitwise, crc_table16, crc_table128};
  const uint16_t table_bytes[4] = {0, 0, sizeof kTable16, sizeof kTable128};
  for (uint8_t v = 0; v < 4; ++v) {
    uint16_t worst = 0, mismatches = 0;
    uint32_t x = 2463534242u;
    for (uint16_t n = 0; n < 4096; ++n) {
      x ^= x << 13;
      x ^= x >> 17;
      x ^= x << 5;
      const auto h = static_cast<uint8_t>(0x80u | (x & 0x7Fu));
      const auto d1 = static_cast<uint8_t>((x >> 8) & 0x7Fu);
      const auto d2 = static_cast<uint8_t>((x >> 16) & 0x7Fu);
      const uint16_t t0 = cycles_now();
      const uint8_t c = variants[v](h, d1, d2);
      const uint16_t t = static_cast<uint16_t>(cycles_now() - t0 - overhead);
      g_sink = c;
      if (t > worst) worst = t;
      if (c != frame_check(h, d1, d2)) ++mismatches;
    }
    out_char('V');
    out_dec(v);
    out_dec(worst);
    out_dec(table_bytes[v]);
    out_dec(mismatches);
    out_char('\n');
  }
  platform_halt();
}
