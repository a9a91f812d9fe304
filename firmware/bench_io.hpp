// The output side of the firmware benchmarks (bench_main.cpp, crc7_variants.cpp): UART0 at
// 2 Mbaud and Timer1 at clk/1 on the ATmega2560 (simavr prints what UART0 sends), stdout on the
// host, where cycles_now() is 0.
#ifndef QUADNAV_FIRMWARE_BENCH_IO_HPP
#define QUADNAV_FIRMWARE_BENCH_IO_HPP

#include <stdint.h>

#if defined(__AVR__)
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#else
#include <stdio.h>
#endif

namespace bench_io {

#if defined(__AVR__)
inline void platform_init() {
  UCSR0A = static_cast<uint8_t>(1u << U2X0);  // 2 Mbaud at 16 MHz: keeps simulated time short
  UBRR0 = 0;
  UCSR0B = static_cast<uint8_t>(1u << TXEN0);
  UCSR0C = static_cast<uint8_t>(3u << UCSZ00);
  TCCR1A = 0;
  TCCR1B = static_cast<uint8_t>(1u << CS10);  // Timer1 at clk/1: one count per CPU cycle
}
inline void out_char(char c) {
  while ((UCSR0A & (1u << UDRE0)) == 0) {
  }
  UDR0 = static_cast<uint8_t>(c);
}
inline uint16_t cycles_now() { return TCNT1; }
[[noreturn]] inline void platform_halt() {
  while ((UCSR0A & (1u << TXC0)) == 0) {  // let the last byte leave
  }
  cli();
  sleep_enable();
  for (;;) sleep_cpu();  // simavr ends the run: sleeping with interrupts off
}
#else
inline void platform_init() {}
inline void out_char(char c) { putchar(c); }
inline uint16_t cycles_now() { return 0; }
inline void platform_halt() { fflush(stdout); }
#endif

inline void out_hex(uint32_t v, uint8_t digits) {
  static const char kHex[] = "0123456789abcdef";
  out_char(' ');
  for (int8_t i = static_cast<int8_t>(digits - 1); i >= 0; --i) {
    out_char(kHex[(v >> (4 * i)) & 0xFu]);
  }
}
inline void out_i32(int32_t v) { out_hex(static_cast<uint32_t>(v), 8); }
inline void out_i16(int16_t v) { out_hex(static_cast<uint16_t>(v), 4); }
inline void out_u16(uint16_t v) { out_hex(v, 4); }
inline void out_dec(uint16_t v) {  // cycles: AVR only
  char digits[5];
  uint8_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10u);
    v = static_cast<uint16_t>(v / 10u);
  } while (v != 0);
  out_char(' ');
  while (n != 0) out_char(digits[--n]);
}

}  // namespace bench_io

#endif  // QUADNAV_FIRMWARE_BENCH_IO_HPP
