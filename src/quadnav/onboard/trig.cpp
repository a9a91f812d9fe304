#include "quadnav/onboard/trig.hpp"

#include "quadnav/onboard/fixed.hpp"
#include "quadnav/onboard/rom.hpp"

namespace quadnav {
namespace onboard {
namespace {

// round(16384 * sin(i * pi / 256)), i = 0..128.
const uint16_t kSinTable[kSinTableSize] QUADNAV_ROM = {
    0, 201, 402, 603, 804, 1005, 1205, 1406, 1606, 1806, 2006, 2205,
    2404, 2603, 2801, 2999, 3196, 3393, 3590, 3786, 3981, 4176, 4370, 4563,
    4756, 4948, 5139, 5330, 5520, 5708, 5897, 6084, 6270, 6455, 6639, 6823,
    7005, 7186, 7366, 7545, 7723, 7900, 8076, 8250, 8423, 8595, 8765, 8935,
    9102, 9269, 9434, 9598, 9760, 9921, 10080, 10238, 10394, 10549, 10702, 10853,
    11003, 11151, 11297, 11442, 11585, 11727, 11866, 12004, 12140, 12274, 12406, 12537,
    12665, 12792, 12916, 13039, 13160, 13279, 13395, 13510, 13623, 13733, 13842, 13949,
    14053, 14155, 14256, 14354, 14449, 14543, 14635, 14724, 14811, 14896, 14978, 15059,
    15137, 15213, 15286, 15357, 15426, 15493, 15557, 15619, 15679, 15736, 15791, 15843,
    15893, 15941, 15986, 16029, 16069, 16107, 16143, 16176, 16207, 16235, 16261, 16284,
    16305, 16324, 16340, 16353, 16364, 16373, 16379, 16383, 16384,
};

// round(atan(i / 128) * 32768 / pi), i = 0..128: binary angles of [0, pi/4].
const uint16_t kAtanTable[kAtanTableSize] QUADNAV_ROM = {
    0, 81, 163, 244, 326, 407, 489, 570, 651, 732, 813, 894,
    975, 1056, 1136, 1217, 1297, 1377, 1457, 1537, 1617, 1696, 1775, 1854,
    1933, 2012, 2090, 2168, 2246, 2324, 2401, 2478, 2555, 2632, 2708, 2784,
    2860, 2935, 3010, 3085, 3159, 3233, 3307, 3380, 3453, 3526, 3599, 3670,
    3742, 3813, 3884, 3955, 4025, 4095, 4164, 4233, 4302, 4370, 4438, 4505,
    4572, 4639, 4705, 4771, 4836, 4901, 4966, 5030, 5094, 5157, 5220, 5282,
    5344, 5406, 5467, 5528, 5589, 5649, 5708, 5768, 5826, 5885, 5943, 6000,
    6058, 6114, 6171, 6227, 6282, 6337, 6392, 6446, 6500, 6554, 6607, 6660,
    6712, 6764, 6815, 6867, 6917, 6968, 7018, 7068, 7117, 7166, 7214, 7262,
    7310, 7358, 7405, 7451, 7498, 7544, 7589, 7635, 7679, 7724, 7768, 7812,
    7856, 7899, 7942, 7984, 8026, 8068, 8110, 8151, 8192,
};

// Linear interpolation between table[seg] and table[seg + 1] at frac / 2^Bits, rounded. The
// tables increase and are fine enough that step * frac < 2^16 (sine: step <= 201, frac < 2^7;
// atan: step <= 82, frac < 2^8), so the product is a 16-bit multiply done inline on the AVR.
template <int Bits>
[[gnu::always_inline]] inline uint16_t interpolate(const uint16_t* table, uint16_t seg,
                                                   uint8_t frac) {
  const uint16_t lo = rom_read_u16(table + seg);
  if (frac == 0) return lo;
  const uint16_t step = static_cast<uint16_t>(rom_read_u16(table + seg + 1) - lo);
  const auto prod = static_cast<uint16_t>(step * frac);
  return static_cast<uint16_t>(lo + static_cast<uint16_t>((prod + (1u << (Bits - 1))) >> Bits));
}

// floor(num * 2^15 / den) for num < den < 2^16: restoring division, 15 steps of 16-bit
// arithmetic (the carry out of the shift stands for bit 16 of the remainder). Cheaper on the
// AVR than the 32-bit library division.
inline uint16_t ratio_q15(uint16_t num, uint16_t den) {
  uint16_t rem = num;
  uint16_t q = 0;
  for (uint8_t i = 0; i < 15; ++i) {
    const bool carry = (rem & 0x8000u) != 0;
    rem = static_cast<uint16_t>(rem << 1);
    q = static_cast<uint16_t>(q << 1);
    if (carry || rem >= den) {
      rem = static_cast<uint16_t>(rem - den);
      q = static_cast<uint16_t>(q | 1u);
    }
  }
  return q;
}

}  // namespace

uint16_t sin_table_entry(int i) { return rom_read_u16(kSinTable + i); }
uint16_t atan_table_entry(int i) { return rom_read_u16(kAtanTable + i); }

namespace {

[[gnu::always_inline]] inline int16_t sin_core(uint16_t a) {
  const bool negative = (a & 0x8000u) != 0;  // angle in [pi, 2 pi): sin(x) = -sin(x - pi)
  a = static_cast<uint16_t>(a & 0x7FFFu);
  if (a > 0x4000u) a = static_cast<uint16_t>(0x8000u - a);  // sin(pi - x) = sin(x)
  // a in [0, 16384]: 128 segments of 128 BAM; at a = 16384 the fraction is 0.
  const uint16_t v =
      interpolate<7>(kSinTable, static_cast<uint16_t>(a >> 7), static_cast<uint8_t>(a & 0x7Fu));
  return negative ? static_cast<int16_t>(-static_cast<int16_t>(v)) : static_cast<int16_t>(v);
}

}  // namespace

int16_t sin_q14(int16_t angle_bam) { return sin_core(static_cast<uint16_t>(angle_bam)); }

int16_t cos_q14(int16_t angle_bam) {
  return sin_core(static_cast<uint16_t>(static_cast<uint16_t>(angle_bam) + 0x4000u));
}

void sin_cos_q14(int16_t angle_bam, int16_t& sin_out, int16_t& cos_out) {
  const auto a = static_cast<uint16_t>(angle_bam);
  sin_out = sin_core(a);
  cos_out = sin_core(static_cast<uint16_t>(a + 0x4000u));  // cos(x) = sin(x + pi/2)
}

int16_t atan2_bam(int32_t y, int32_t x) {
  // Magnitudes as unsigned, so that INT32_MIN is fine.
  const uint32_t ax = x < 0 ? 0u - static_cast<uint32_t>(x) : static_cast<uint32_t>(x);
  const uint32_t ay = y < 0 ? 0u - static_cast<uint32_t>(y) : static_cast<uint32_t>(y);
  const bool steep = ay > ax;  // octant above the diagonal: use atan(x/y) = pi/2 - atan(y/x)
  uint32_t num = steep ? ax : ay;
  uint32_t den = steep ? ay : ax;
  if (den == 0) return 0;
  // Scale both below 2^16 (num <= den is kept): whole bytes while den >= 2^21 (it stays
  // >= 2^13), then single bits (at most 5), so den ends in [2^13, 2^16) and the ratio loses at
  // most 2^-13 of relative precision (0.007 deg).
  while (den >= 0x200000u) {
    num >>= 8;
    den >>= 8;
  }
  while (den >= 0x10000u) {
    num >>= 1;
    den >>= 1;
  }
  // ratio = min/max in Q15, in [0, 32768]; 128 segments of 256.
  const uint16_t n16 = static_cast<uint16_t>(num);
  const uint16_t d16 = static_cast<uint16_t>(den);
  const uint16_t ratio = n16 == d16 ? uint16_t{32768} : ratio_q15(n16, d16);
  int32_t angle = interpolate<8>(kAtanTable, static_cast<uint16_t>(ratio >> 8),
                              static_cast<uint8_t>(ratio & 0xFFu));
  if (steep) angle = 16384 - angle;  // [0, pi/2]
  if (x < 0) angle = 32768 - angle;  // [0, pi]
  if (y < 0) angle = -angle;         // [-pi, pi]
  return wrap16(angle);
}

}  // namespace onboard
}  // namespace quadnav
