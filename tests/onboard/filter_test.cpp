// The fixed-point attitude filter (8-3)..(8-5) against its floating-point reference and the
// truth of synthetic flights.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "quadnav/onboard/attitude_filter.hpp"
#include "quadnav/onboard/host_scaling.hpp"
#include "reference.hpp"

namespace quadnav::onboard {
namespace {

using test::kDegPerRad;

struct RunResult {
  double rms_fixed_float_deg[2]{0.0, 0.0};   // roll, pitch
  double rms_float_truth_deg[2]{0.0, 0.0};
  double rms_fixed_truth_deg[2]{0.0, 0.0};
  double final_bias_counts[2]{0.0, 0.0};
  double final_float_bias_counts[2]{0.0, 0.0};
};

// Runs both filters over a flight; RMS over the part after skip_s (initial convergence).
RunResult run_flight(const test::FlightSpec& spec, std::uint64_t seed, double skip_s,
                     double roll_c, double pitch_c) {
  const host::AppCScale sc;
  const SensorZero zero;
  const auto flight = test::make_flight(spec, zero, seed);
  const AttitudeAxisParams rp = roll_axis_params();
  const AttitudeAxisParams pp = pitch_axis_params();
  const test::FloatAxisParams rf = test::float_params_like(rp, roll_c);
  const test::FloatAxisParams pf = test::float_params_like(pp, pitch_c);
  AttitudeAxisState rs, ps;
  test::FloatAxisState rfs, pfs;
  const double units_rad[2] = {host::roll_unit_rad(sc), host::pitch_unit_rad(sc)};
  double sum_ff[2] = {0, 0}, sum_ft[2] = {0, 0}, sum_xt[2] = {0, 0};
  std::size_t count = 0;
  for (std::size_t k = 0; k < flight.size(); ++k) {
    const SlotInput& in = flight[k].input;
    const int16_t p = counts_minus_zero(in.gyro_x, zero.gyro_x);
    const int16_t q = counts_minus_zero(in.gyro_y, zero.gyro_y);
    const int16_t ay = counts_minus_zero(in.acc_y, zero.acc_y);
    const int16_t ax = counts_minus_zero(in.acc_x, zero.acc_x);
    attitude_axis_step(rp, rs, p, ay);
    attitude_axis_step(pp, ps, q, ax);
    test::float_axis_step(rf, rfs, p, ay);
    test::float_axis_step(pf, pfs, q, ax);
    if (static_cast<double>(k) * sc.filter_dt_s < skip_s) continue;
    const double fixed[2] = {rs.angle_q8 / 256.0, ps.angle_q8 / 256.0};
    const double flt[2] = {rfs.angle, pfs.angle};
    const double truth[2] = {flight[k].roll_rad, flight[k].pitch_rad};
    for (int a = 0; a < 2; ++a) {
      const double df = (fixed[a] - flt[a]) * units_rad[a] * kDegPerRad;
      const double dt = (flt[a] * units_rad[a] - truth[a]) * kDegPerRad;
      const double dx = (fixed[a] * units_rad[a] - truth[a]) * kDegPerRad;
      sum_ff[a] += df * df;
      sum_ft[a] += dt * dt;
      sum_xt[a] += dx * dx;
    }
    ++count;
  }
  RunResult r;
  for (int a = 0; a < 2; ++a) {
    r.rms_fixed_float_deg[a] = std::sqrt(sum_ff[a] / static_cast<double>(count));
    r.rms_float_truth_deg[a] = std::sqrt(sum_ft[a] / static_cast<double>(count));
    r.rms_fixed_truth_deg[a] = std::sqrt(sum_xt[a] / static_cast<double>(count));
  }
  r.final_bias_counts[0] = rs.bias_q24 / 16777216.0;
  r.final_bias_counts[1] = ps.bias_q24 / 16777216.0;
  r.final_float_bias_counts[0] = rfs.bias;
  r.final_float_bias_counts[1] = pfs.bias;
  return r;
}

TEST(AttitudeFilter, DefaultParametersFollowFromAppendixC) {
  const host::AppCScale sc;
  const AttitudeAxisParams roll = host::derive_roll_params(sc);
  const AttitudeAxisParams def = roll_axis_params();
  EXPECT_EQ(roll.measurement_gain_q7, def.measurement_gain_q7);
  EXPECT_EQ(roll.angle_gain_q16, def.angle_gain_q16);
  EXPECT_EQ(roll.bias_gain_q32, def.bias_gain_q32);
  EXPECT_EQ(roll.angle_limit, def.angle_limit);
  EXPECT_EQ(roll.bias_limit, def.bias_limit);
  EXPECT_EQ(roll.bam_per_unit_q15, def.bam_per_unit_q15);
  EXPECT_EQ(roll.angle_limit, 21796);  // pi/2 in roll units
  const AttitudeAxisParams pitch = host::derive_pitch_params(sc);
  const AttitudeAxisParams pdef = pitch_axis_params();
  EXPECT_EQ(pitch.measurement_gain_q7, pdef.measurement_gain_q7);
  EXPECT_EQ(pitch.angle_limit, pdef.angle_limit);
  EXPECT_EQ(pitch.bam_per_unit_q15, pdef.bam_per_unit_q15);
  EXPECT_EQ(pitch.angle_gain_q16, pdef.angle_gain_q16);
  EXPECT_EQ(pitch.bias_gain_q32, pdef.bias_gain_q32);
  EXPECT_EQ(pitch.bias_limit, pdef.bias_limit);
  EXPECT_EQ(attitude_params_check(def), ParamStatus::ok);
  EXPECT_EQ(attitude_params_check(pdef), ParamStatus::ok);
  // The printed K, read as [-1/400, 1/4e6], within the rounding of the Q formats.
  EXPECT_NEAR(def.angle_gain_q16 / 65536.0, -1.0 / 400.0, 0.5 / 65536.0);
  EXPECT_NEAR(def.bias_gain_q32 / 4294967296.0, 1.0 / 4.0e6, 0.5 / 4294967296.0);
  // Roll C is negative and pitch C positive, as the printed -100 / +100 (8-2).
  EXPECT_LT(def.measurement_gain_q7, 0);
  EXPECT_GT(pdef.measurement_gain_q7, 0);
}

TEST(AttitudeFilter, FixedPointMatchesFloatReferenceOnSyntheticFlights) {
  const host::AppCScale sc;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const RunResult r = run_flight(test::FlightSpec{}, seed, 0.0, host::roll_measurement_gain(sc),
                                   host::pitch_measurement_gain(sc));
    for (int a = 0; a < 2; ++a) {
      EXPECT_LE(r.rms_fixed_float_deg[a], 0.5) << "seed " << seed << " axis " << a;
      // Bias agreement with the reference, in gyro counts.
      EXPECT_NEAR(r.final_bias_counts[a], r.final_float_bias_counts[a], 0.05);
    }
    RecordProperty("rms_fixed_float_roll_deg_seed" + std::to_string(seed),
                   std::to_string(r.rms_fixed_float_deg[0]));
  }
}

TEST(AttitudeFilter, BiasIsTrackedAndAnglesFollowTheTruth) {
  const host::AppCScale sc;
  test::FlightSpec spec;
  spec.duration_s = 150.0;
  for (std::uint64_t seed = 11; seed <= 13; ++seed) {
    const RunResult r = run_flight(spec, seed, 30.0, host::roll_measurement_gain(sc),
                                   host::pitch_measurement_gain(sc));
    // Filter time constants: angle 400 steps (1 s), bias about 10^4 steps (26 s).
    EXPECT_NEAR(r.final_bias_counts[0], spec.gyro_bias_x_counts, 0.3) << "seed " << seed;
    EXPECT_NEAR(r.final_bias_counts[1], spec.gyro_bias_y_counts, 0.3) << "seed " << seed;
    RecordProperty("rms_fixed_truth_roll_deg_seed" + std::to_string(seed),
                   std::to_string(r.rms_fixed_truth_deg[0]));
    RecordProperty("final_bias_x_counts_seed" + std::to_string(seed),
                   std::to_string(r.final_bias_counts[0]));
    // Small-angle filter on +/-15 deg manoeuvres with App. A-2 noise.
    EXPECT_LE(r.rms_fixed_truth_deg[0], 1.5) << "seed " << seed;
    EXPECT_LE(r.rms_fixed_truth_deg[1], 1.5) << "seed " << seed;
  }
}

TEST(AttitudeFilter, ThePrintedCOfHundredMisScalesTheAccelerometerAngle) {
  // With C = -/+100 the accelerometer angle is 100 * 100 = 10^4 units per rad while the gyro
  // integrates 1/(dt s_g) = 13876 (roll) units per rad, so below the filter's crossover
  // (|K1| / (2 pi dt) = 0.15 Hz) the estimate shrinks by 28 %. Slow manoeuvres, no gyro bias.
  const host::AppCScale sc;
  test::FlightSpec spec;
  spec.duration_s = 60.0;
  spec.gyro_bias_x_counts = 0.0;
  spec.gyro_bias_y_counts = 0.0;
  spec.max_frequency_hz = 0.1;
  spec.yaw_rate_rad_s = 0.0;  // (8-3) integrates body rates: a turn couples into roll/pitch
  const RunResult derived = run_flight(spec, 21, 5.0, host::roll_measurement_gain(sc),
                                       host::pitch_measurement_gain(sc));
  const RunResult printed = run_flight(spec, 21, 5.0, -100.0, 100.0);
  RecordProperty("rms_truth_roll_deg_derived_c", std::to_string(derived.rms_float_truth_deg[0]));
  RecordProperty("rms_truth_roll_deg_printed_c", std::to_string(printed.rms_float_truth_deg[0]));
  RecordProperty("rms_truth_pitch_deg_derived_c", std::to_string(derived.rms_float_truth_deg[1]));
  RecordProperty("rms_truth_pitch_deg_printed_c", std::to_string(printed.rms_float_truth_deg[1]));
  for (int a = 0; a < 2; ++a) {
    EXPECT_LE(derived.rms_float_truth_deg[a], 1.0) << a;
    EXPECT_GT(printed.rms_float_truth_deg[a], 2.0 * derived.rms_float_truth_deg[a]) << a;
  }
}

TEST(AttitudeFilter, ConvergesToAStaticTiltWithTheTimeConstantOfK1) {
  // Level start, then a constant accelerometer reading of 10 deg roll with zero rate. With the
  // bias row off the angle approaches C*A as 1 - (1 + K1)^n: 63 % after 400 steps.
  AttitudeAxisParams p = roll_axis_params();
  p.bias_gain_q32 = 0;
  AttitudeAxisState s;
  const int16_t acc = -17;  // A_y = -g sin(phi): 17 counts is 0.17 rad
  const double target = p.measurement_gain_q7 / 128.0 * acc;
  for (int k = 0; k < 400; ++k) attitude_axis_step(p, s, 0, acc);
  EXPECT_NEAR((s.angle_q8 / 256.0) / target, 1.0 - std::pow(1.0 - 164.0 / 65536.0, 400.0), 0.002);
  EXPECT_EQ(s.bias_q24, 0);
  // With the bias row on, the bias first absorbs part of the step, and after about 5 bias time
  // constants (K2/|K1| = 1e-4 per step) angle and bias settle at C*A and 0.
  p = roll_axis_params();
  AttitudeAxisState t;
  for (int k = 0; k < 400; ++k) attitude_axis_step(p, t, 0, acc);
  EXPECT_LT(t.bias_q24, 0);
  for (int k = 0; k < 60000; ++k) attitude_axis_step(p, t, 0, acc);
  EXPECT_NEAR(t.angle_q8 / 256.0, target, 2.0);  // 2 units = 0.01 deg
  EXPECT_NEAR(t.bias_q24 / 16777216.0, 0.0, 0.005);
}

TEST(AttitudeFilter, AnglesAndBiasStayBoundedUnderFullScaleInputs) {
  const AttitudeAxisParams p = roll_axis_params();
  AttitudeAxisState s;
  for (int k = 0; k < 200000; ++k) attitude_axis_step(p, s, 1023, 1023);
  EXPECT_LE(std::abs(s.angle_q8), p.angle_limit * 256);
  EXPECT_LE(std::abs(s.bias_q24), p.bias_limit * 16777216);
  // A rate at full scale against a level accelerometer pins the prediction at the limit; the
  // correction then pulls it in by |K1| of the limit, and the bias integrates toward the rate.
  AttitudeAxisState t;
  const double lim = p.angle_limit * 256.0;
  for (int k = 0; k < 50; ++k) attitude_axis_step(p, t, 1023, 0);
  EXPECT_NEAR(t.angle_q8, lim * (1.0 - 164.0 / 65536.0), 2.0);
  EXPECT_GT(t.bias_q24, 0);
  for (int k = 0; k < 100; ++k) attitude_axis_step(p, t, -32768, 0);
  EXPECT_NEAR(t.angle_q8, -lim * (1.0 - 164.0 / 65536.0), 2.0);
}

TEST(AttitudeFilter, SameInputGivesTheSameOutput) {
  const auto flight = test::make_flight(test::FlightSpec{10.0}, SensorZero{}, 5);
  FlightParams params;
  FlightState a, b;
  std::vector<SlotOutput> out_a, out_b;
  for (const auto& f : flight) {
    SlotOutput o;
    flight_slot_step(params, a, f.input, o);
    out_a.push_back(o);
  }
  for (const auto& f : flight) {
    SlotOutput o;
    flight_slot_step(params, b, f.input, o);
    out_b.push_back(o);
  }
  ASSERT_EQ(out_a.size(), out_b.size());
  for (std::size_t i = 0; i < out_a.size(); ++i) {
    ASSERT_EQ(out_a[i].estimate.roll_units, out_b[i].estimate.roll_units);
    ASSERT_EQ(out_a[i].estimate.pitch_units, out_b[i].estimate.pitch_units);
    ASSERT_EQ(out_a[i].estimate.yaw_bam, out_b[i].estimate.yaw_bam);
    for (int m = 0; m < 4; ++m) {
      ASSERT_EQ(out_a[i].control.motor_pwm[m], out_b[i].control.motor_pwm[m]);
    }
  }
  EXPECT_EQ(a.roll.angle_q8, b.roll.angle_q8);
  EXPECT_EQ(a.pitch.bias_q24, b.pitch.bias_q24);
  // And a different seed gives a different flight (the comparison above can fail).
  const auto other = test::make_flight(test::FlightSpec{10.0}, SensorZero{}, 6);
  FlightState c;
  SlotOutput o;
  for (const auto& f : other) flight_slot_step(params, c, f.input, o);
  EXPECT_NE(c.roll.angle_q8, a.roll.angle_q8);
}

TEST(AttitudeFilter, ParameterCheckRejectsWrongSignsAndRangesOutsideTheOverflowProof) {
  AttitudeAxisParams p = roll_axis_params();
  EXPECT_EQ(attitude_params_check(p), ParamStatus::ok);
  p.angle_gain_q16 = 1;
  EXPECT_EQ(attitude_params_check(p), ParamStatus::bad_angle_gain);
  p = roll_axis_params();
  p.bias_gain_q32 = -1;
  EXPECT_EQ(attitude_params_check(p), ParamStatus::bad_bias_gain);
  p = roll_axis_params();
  p.angle_limit = 0;
  EXPECT_EQ(attitude_params_check(p), ParamStatus::bad_angle_limit);
  p = roll_axis_params();
  p.bias_limit = 128;
  EXPECT_EQ(attitude_params_check(p), ParamStatus::bad_bias_limit);
}

}  // namespace
}  // namespace quadnav::onboard
