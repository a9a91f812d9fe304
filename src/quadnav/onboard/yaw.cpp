#include "quadnav/onboard/yaw.hpp"

namespace quadnav {
namespace onboard {

int16_t yaw_tilt_compensated_bam(int16_t mx, int16_t my, int16_t mz, int16_t roll_bam,
                                 int16_t pitch_bam) {
  int16_t sin_roll = 0, cos_roll = 0, sin_pitch = 0, cos_pitch = 0;
  sin_cos_q14(roll_bam, sin_roll, cos_roll);
  sin_cos_q14(pitch_bam, sin_pitch, cos_pitch);
  int32_t x_h = 0;
  int32_t y_h = 0;
  yaw_horizontal_field<int32_t>(mx, my, mz, sin_roll, cos_roll, sin_pitch, cos_pitch, x_h, y_h);
  return atan2_bam(-y_h, x_h);  // (8-6); |y_h| <= 2^28, so the negation cannot overflow
}

int16_t yaw_small_angle_bam(int16_t mx, int16_t my) {
  return atan2_bam(-int32_t{my}, int32_t{mx});  // (8-9)
}

}  // namespace onboard
}  // namespace quadnav
