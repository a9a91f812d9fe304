// Table-based trigonometry on binary angles (BAM): int16, 65536 = one turn, so 16384 = pi/2
// and -32768 = -pi. Wrap-around of int16 binary angles is the wrap of the circle.
#ifndef QUADNAV_ONBOARD_TRIG_HPP
#define QUADNAV_ONBOARD_TRIG_HPP

#include <stdint.h>

namespace quadnav {
namespace onboard {

// sin in Q14 (16384 = 1.0). Quarter-wave table of 129 entries (pi/256 apart) with linear
// interpolation. Any input; output in [-16384, 16384]; |error| <= 1.5 LSB (9e-5): 0.31 LSB
// interpolation error plus the rounding of the table and of the result.
int16_t sin_q14(int16_t angle_bam);

// cos in Q14: sin of angle + pi/2. Same range and error as sin_q14.
int16_t cos_q14(int16_t angle_bam);

// Both at once (one call on the target): sin_out = sin_q14(angle), cos_out = cos_q14(angle).
void sin_cos_q14(int16_t angle_bam, int16_t& sin_out, int16_t& cos_out);

// atan2(y, x) as a binary angle in [-32768, 32767] (-pi and pi are the same angle; atan2 of
// (0, negative x) returns -32768). Octant reduction to a ratio min/max in Q15, a 129-entry
// table of atan over [0, 1] with linear interpolation, and the octant rebuilt. Inputs: any
// int32, scale-free; atan2(0, 0) = 0. |error| <= 0.02 deg (about 3.6 BAM) over all inputs:
// the table (129 entries, interpolation error 0.0003 deg), its rounding (0.5 BAM), the
// truncated Q15 ratio (1/32768 rad) and the scaling of inputs above 2^16 (2^-13 relative,
// 0.007 deg).
int16_t atan2_bam(int32_t y, int32_t x);

// The tables, exposed so that the host tests can check every entry.
constexpr int kSinTableSize = 129;   // sin(i*pi/256), i = 0..128, Q14
constexpr int kAtanTableSize = 129;  // atan(i/128), i = 0..128, BAM
uint16_t sin_table_entry(int i);
uint16_t atan_table_entry(int i);

}  // namespace onboard
}  // namespace quadnav

#endif  // QUADNAV_ONBOARD_TRIG_HPP
