// No overflow for any input: the onboard templates are run with an int64 shadow that counts
// every intermediate outside the int32 range, on >= 1e5 random sequences at full ADC scale
// (and beyond, over the whole int16 input range) plus the extremes; the shadow's results must
// equal the int32 build bit for bit, and the documented bounds must hold.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>

#include "checked_int.hpp"
#include "quadnav/onboard/attitude_filter.hpp"
#include "quadnav/onboard/controller.hpp"
#include "quadnav/onboard/yaw.hpp"

namespace quadnav::onboard {
namespace {

using test::CheckedInt32;

int16_t rand_i16(std::mt19937_64& rng, int lo, int hi) {
  return static_cast<int16_t>(lo + static_cast<int>(rng() % static_cast<std::uint64_t>(hi - lo + 1)));
}

// Random parameters anywhere inside attitude_params_check's ranges, half the time the extremes.
AttitudeAxisParams random_axis_params(std::mt19937_64& rng) {
  AttitudeAxisParams p;
  const bool extreme = (rng() & 1u) != 0;
  p.measurement_gain_q7 = extreme ? ((rng() & 1u) ? int16_t{-32768} : int16_t{32767})
                                  : rand_i16(rng, -32768, 32767);
  p.angle_gain_q16 = extreme ? int16_t{-32768} : rand_i16(rng, -32768, 0);
  p.bias_gain_q32 = extreme ? int16_t{32767} : rand_i16(rng, 0, 32767);
  p.angle_limit = extreme ? int16_t{32767} : rand_i16(rng, 1, 32767);
  p.bias_limit = extreme ? int16_t{127} : rand_i16(rng, 0, 127);
  return p;
}

// One step of both builds; returns false on any difference.
bool step_both(const AttitudeAxisParams& p, AttitudeAxisState& s, CheckedInt32& angle,
               CheckedInt32& bias, int16_t rate, int16_t acc) {
  attitude_axis_step(p, s, rate, acc);
  attitude_axis_update<CheckedInt32>(p, angle, bias, rate, acc);
  return angle.value() == s.angle_q8 && bias.value() == s.bias_q24 &&
         std::abs(s.angle_q8) <= int32_t{p.angle_limit} * 256 &&
         std::abs(s.bias_q24) <= int32_t{p.bias_limit} * 16777216;
}

TEST(Overflow, AttitudeFilterOverRandomSequencesAndExtremes) {
  test::reset_overflow_count();
  std::mt19937_64 rng(20080601);
  constexpr int kSequences = 100000;
  constexpr int kSteps = 48;
  int mismatches = 0;
  for (int n = 0; n < kSequences; ++n) {
    const AttitudeAxisParams p = random_axis_params(rng);
    ASSERT_EQ(attitude_params_check(p), ParamStatus::ok);
    AttitudeAxisState s;
    // Start anywhere inside the bounds.
    s.angle_q8 = static_cast<int32_t>(static_cast<int64_t>(rng() % (2u * p.angle_limit * 256u + 1u)) -
                                      int64_t{p.angle_limit} * 256);
    s.bias_q24 = static_cast<int32_t>(
        static_cast<int64_t>(rng() % (2ull * static_cast<std::uint64_t>(p.bias_limit) * 16777216ull + 1ull)) -
        int64_t{p.bias_limit} * 16777216);
    CheckedInt32 angle(s.angle_q8), bias(s.bias_q24);
    const int mode = n % 4;  // 0,1: ADC scale; 2: whole int16; 3: rails
    for (int k = 0; k < kSteps; ++k) {
      int16_t rate = 0;
      int16_t acc = 0;
      if (mode <= 1) {  // raw counts 0..1023 minus a zero of 0..1023
        rate = static_cast<int16_t>(rand_i16(rng, 0, 1023) - rand_i16(rng, 0, 1023));
        acc = static_cast<int16_t>(rand_i16(rng, 0, 1023) - rand_i16(rng, 0, 1023));
      } else if (mode == 2) {
        rate = rand_i16(rng, -32768, 32767);
        acc = rand_i16(rng, -32768, 32767);
      } else {
        rate = (rng() & 1u) ? int16_t{-32768} : int16_t{32767};
        acc = (rng() & 1u) ? int16_t{-32768} : int16_t{32767};
      }
      if (!step_both(p, s, angle, bias, rate, acc)) ++mismatches;
    }
  }
  // Long constant extremes: the bias walks to its limit and stays there.
  const int16_t rails[] = {-32768, -1023, 0, 1023, 32767};
  for (const int16_t rate : rails) {
    for (const int16_t acc : rails) {
      std::mt19937_64 prng(static_cast<std::uint64_t>(rate * 7 + acc));
      AttitudeAxisParams p = random_axis_params(prng);
      p.angle_gain_q16 = -32768;
      p.bias_gain_q32 = 32767;
      p.angle_limit = 32767;
      p.bias_limit = 127;
      AttitudeAxisState s;
      CheckedInt32 angle(0), bias(0);
      for (int k = 0; k < 30000; ++k) {
        if (!step_both(p, s, angle, bias, rate, acc)) ++mismatches;
      }
    }
  }
  EXPECT_EQ(test::overflow_count(), 0);
  EXPECT_EQ(mismatches, 0);
}

TEST(Overflow, TheShadowDetectsAnOverflow) {
  // The check itself can fail: a bias limit outside the proven range overflows int32.
  test::reset_overflow_count();
  AttitudeAxisParams p;
  p.bias_limit = 200;  // 200 * 2^24 > 2^31
  EXPECT_NE(attitude_params_check(p), ParamStatus::ok);
  CheckedInt32 angle(0), bias(0);
  attitude_axis_update<CheckedInt32>(p, angle, bias, 100, 0);
  EXPECT_GT(test::overflow_count(), 0);
  test::reset_overflow_count();
}

TEST(Overflow, ControllerOverRandomInputs) {
  test::reset_overflow_count();
  std::mt19937_64 rng(8);
  int mismatches = 0;
  for (int n = 0; n < 100000; ++n) {
    ControllerParams prm;
    const bool extreme = n % 2 == 0;
    auto gain = [&]() {
      return extreme ? ((rng() & 1u) ? int16_t{-32768} : int16_t{32767})
                     : rand_i16(rng, -32768, 32767);
    };
    ControllerGains& g = prm.gains;
    for (int16_t* gp : {&g.rate_roll_q8, &g.rate_pitch_q8, &g.rate_yaw_q8, &g.angle_roll_q8,
                        &g.angle_pitch_q8, &g.angle_yaw_q8, &g.rc_throttle_q8, &g.rc_roll_q8,
                        &g.rc_pitch_q8, &g.rc_yaw_q8, &g.height_q8, &g.climb_rate_q8,
                        &g.position_x_q8, &g.velocity_x_q8, &g.position_y_q8, &g.velocity_y_q8}) {
      *gp = gain();
    }
    prm.mode = (rng() & 1u) ? ControlMode::rate_and_angle : ControlMode::rate_only;
    prm.rc_stick_span_ticks = static_cast<uint16_t>(rand_i16(rng, 1, 4000));
    prm.rc_throttle_span_ticks = static_cast<uint16_t>(rand_i16(rng, 1, 4000));
    prm.rc_neutral_ticks = static_cast<uint16_t>(rng());
    prm.rc_throttle_min_ticks = static_cast<uint16_t>(rng());
    prm.pwm_min = rand_i16(rng, 0, 1000);
    prm.pwm_max = static_cast<int16_t>(prm.pwm_min + rand_i16(rng, 0, 30000));
    prm.roll_setpoint_limit = rand_i16(rng, 0, 32767);
    prm.pitch_setpoint_limit = rand_i16(rng, 0, 32767);
    ASSERT_EQ(controller_params_check(prm), ParamStatus::ok);
    ControllerCommand cmd;
    AttitudeEstimate est;
    auto any16 = [&]() {
      return extreme ? ((rng() & 1u) ? int16_t{-32768} : int16_t{32767})
                     : rand_i16(rng, -32768, 32767);
    };
    cmd.rc.throttle_ticks = static_cast<uint16_t>(rng());
    cmd.rc.roll_ticks = static_cast<uint16_t>(rng());
    cmd.rc.pitch_ticks = static_cast<uint16_t>(rng());
    cmd.rc.yaw_ticks = static_cast<uint16_t>(rng());
    cmd.yaw_setpoint_bam = any16();
    est.roll_units = any16(); est.pitch_units = any16(); est.yaw_bam = any16();
    est.rate_roll_counts = any16(); est.rate_pitch_counts = any16(); est.rate_yaw_counts = any16();
    OuterLoopInput& o = cmd.outer;
    o.height_valid = (rng() & 1u) != 0;
    o.position_valid = (rng() & 1u) != 0;
    o.z_mm = any16(); o.z_setpoint_mm = any16(); o.z_rate_mm_s = any16();
    o.x_mm = any16(); o.x_setpoint_mm = any16(); o.x_rate_mm_s = any16();
    o.y_mm = any16(); o.y_setpoint_mm = any16(); o.y_rate_mm_s = any16();
    ControllerOutput a, b;
    controller_step(prm, cmd, est, a);
    controller_update<CheckedInt32>(prm, cmd, est, b);
    for (int m = 0; m < 4; ++m) {
      if (a.motor_pwm[m] != b.motor_pwm[m]) ++mismatches;
      if (a.motor_pwm[m] < prm.pwm_min || a.motor_pwm[m] > prm.pwm_max) ++mismatches;
    }
    if (a.u_roll != b.u_roll || a.u_yaw != b.u_yaw || a.u_throttle != b.u_throttle) ++mismatches;
  }
  EXPECT_EQ(test::overflow_count(), 0);
  EXPECT_EQ(mismatches, 0);
}

TEST(Overflow, YawHorizontalFieldOverAllMagnetometerExtremes) {
  test::reset_overflow_count();
  std::mt19937_64 rng(3);
  const int16_t rails[] = {-32768, -32767, -1, 0, 1, 32767};
  const int16_t trig[] = {-16384, -11585, 0, 11585, 16384};
  int checked = 0;
  for (int16_t mx : rails) for (int16_t my : rails) for (int16_t mz : rails)
    for (int16_t sr : trig) for (int16_t cr : trig) for (int16_t sp : trig) for (int16_t cp : trig) {
      CheckedInt32 xh, yh;
      yaw_horizontal_field<CheckedInt32>(mx, my, mz, sr, cr, sp, cp, xh, yh);
      ++checked;
    }
  for (int n = 0; n < 200000; ++n) {
    const int16_t roll = rand_i16(rng, -32768, 32767);
    const int16_t pitch = rand_i16(rng, -32768, 32767);
    CheckedInt32 xh, yh;
    yaw_horizontal_field<CheckedInt32>(rand_i16(rng, -32768, 32767), rand_i16(rng, -32768, 32767),
                                       rand_i16(rng, -32768, 32767), sin_q14(roll), cos_q14(roll),
                                       sin_q14(pitch), cos_q14(pitch), xh, yh);
    (void)-yh;  // the negation in (8-6)
  }
  EXPECT_GT(checked, 0);
  EXPECT_EQ(test::overflow_count(), 0);
}

}  // namespace
}  // namespace quadnav::onboard
