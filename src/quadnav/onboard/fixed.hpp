// Fixed-point helpers shared by the onboard code (C++14, freestanding, <stdint.h> only).
//
// Conventions used in every onboard file:
// - "Qn" means a signed integer holding value * 2^n.
// - Left shifts of signed values are written as multiplications (a left shift of a negative
//   value is undefined in C++14); right shifts of signed values are arithmetic (checked below;
//   GCC documents this for every target, avr-gcc included).
// - int is 16 bits on the AVR: every product that can exceed 16 bits is formed from operands
//   cast to int32_t first, so host and target compute the same bits.
#ifndef QUADNAV_ONBOARD_FIXED_HPP
#define QUADNAV_ONBOARD_FIXED_HPP

#include <stdint.h>

namespace quadnav {
namespace onboard {

static_assert((-3 >> 1) == -2, "onboard code needs arithmetic right shift of negative values");
static_assert(static_cast<int32_t>(-3) / 2 == -1, "division must truncate toward zero");

constexpr int32_t kInt16Max = 32767;
constexpr int32_t kInt16Min = -32768;

// Clamp x to [lo, hi]; lo <= hi. Works for int32_t and for the checked shadow type of the tests.
template <typename W>
inline W clamp(W x, W lo, W hi) {
  return x < lo ? lo : (hi < x ? hi : x);
}

// x / 2^n rounded to nearest, halves toward +infinity: (x + 2^(n-1)) >> n, 1 <= n <= 30.
// Overflow: the caller guarantees x + 2^(n-1) fits the type of x.
template <int N, typename W>
inline W shift_round(W x) {
  static_assert(N >= 1 && N <= 30, "shift out of range");
  return (x + W(int32_t{1} << (N - 1))) >> N;
}

// a * b, the exact 32-bit product of two int16 (no overflow is possible). On the AVR this is
// the four-multiply sequence of Atmel's application note AVR201 (MULS/MUL/MULSU, about 17
// cycles inline) instead of a call to libgcc's __mulhisi3 (about 45 cycles with the call); on
// the host it is the plain product. The benchmark checks both give the same bits.
inline int32_t mul16(int16_t a, int16_t b) {
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
  int32_t r;
  uint8_t zero;
  __asm__(
      "clr %[z]\n\t"
      "muls %B[a], %B[b]\n\t"   // ah * bh, signed
      "movw %C[r], r0\n\t"
      "mul %A[a], %A[b]\n\t"    // al * bl, unsigned
      "movw %A[r], r0\n\t"
      "mulsu %B[a], %A[b]\n\t"  // ah * bl, signed * unsigned; C = sign of the product
      "sbc %D[r], %[z]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mulsu %B[b], %A[a]\n\t"  // bh * al
      "sbc %D[r], %[z]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "clr r1"                    // r1 is avr-gcc's zero register
      : [r] "=&r"(r), [z] "=&r"(zero)
      : [a] "a"(a), [b] "a"(b));
  return r;
#else
  return int32_t{a} * int32_t{b};
#endif
}

// Saturate an int32 to int16.
inline int16_t sat16(int32_t x) {
  return static_cast<int16_t>(clamp<int32_t>(x, kInt16Min, kInt16Max));
}

// Wrap an int32 onto the int16 circle (binary angles: 65536 = one turn), without relying on
// the implementation-defined narrowing of out-of-range values.
inline int16_t wrap16(int32_t x) {
  const uint16_t u = static_cast<uint16_t>(static_cast<uint32_t>(x) & 0xFFFFu);
  return u >= 0x8000u ? static_cast<int16_t>(static_cast<int32_t>(u) - 65536)
                      : static_cast<int16_t>(u);
}

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_FIXED_HPP
