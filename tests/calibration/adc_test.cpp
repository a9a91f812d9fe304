// Counts <-> SI round trips of every App. C model (adc.hpp), over every value of each format.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "helpers.hpp"
#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/ir_signal.hpp"

namespace quadnav::calibration {
namespace {

GyroCalibration odd_gyro() {
  GyroCalibration g;
  g.zero_counts = {507.37, 519.81, 498.02};  // non-integer zeros, as a static segment gives
  return g;
}

AccelCalibration odd_accel() {
  AccelCalibration a;
  a.zero_counts = {505.5, 516.25, 509.9};
  return a;
}

TEST(CalibrationAdc, EveryGyroCountRoundTripsThroughSi) {
  const GyroCalibration g = odd_gyro();
  for (int axis = 0; axis < 3; ++axis) {
    for (int c = 1; c <= 1022; ++c) {
      const double rate = gyro_to_si(g, axis, c);
      const Counts back = gyro_to_counts(g, axis, rate);
      ASSERT_EQ(back.value, c) << "axis " << axis;
      ASSERT_FALSE(back.clipped);
    }
  }
}

TEST(CalibrationAdc, GyroSiRoundTripsWithinHalfAStep) {
  const GyroCalibration g = odd_gyro();
  Generator gen(11);
  for (int axis = 0; axis < 3; ++axis) {
    const double s = g.scale_rad_s_per_count[static_cast<std::size_t>(axis)];
    for (int i = 0; i < 20000; ++i) {
      const double rate = (2.0 * math::uniform01(gen) - 1.0) * 480.0 * s;
      const Counts c = gyro_to_counts(g, axis, rate);
      ASSERT_FALSE(c.clipped);
      ASSERT_LE(std::fabs(gyro_to_si(g, axis, c.value) - rate), 0.5 * s * (1.0 + 1e-12));
    }
  }
}

TEST(CalibrationAdc, TenBitChannelsClipAndSaySo) {
  const GyroCalibration g;
  const Counts hi = gyro_to_counts(g, 0, 100.0);
  const Counts lo = gyro_to_counts(g, 1, -100.0);
  const Counts nan = gyro_to_counts(g, 2, std::nan(""));
  EXPECT_EQ(hi.value, 1023);
  EXPECT_TRUE(hi.clipped);
  EXPECT_EQ(lo.value, 0);
  EXPECT_TRUE(lo.clipped);
  EXPECT_TRUE(nan.clipped);
  // The last representable value is not clipped; half a step beyond it is.
  const double s = g.scale_rad_s_per_count[0];
  EXPECT_FALSE(gyro_to_counts(g, 0, (1023.0 - 512.0) * s).clipped);
  EXPECT_TRUE(gyro_to_counts(g, 0, (1023.0 - 512.0 + 0.6) * s).clipped);
  const AccelCalibration a;
  EXPECT_TRUE(accel_to_counts(a, 2, -60.0).clipped);  // ADXL330 at ~6 g on a 1/100 g scale
}

TEST(CalibrationAdc, EveryAccelerometerCountRoundTripsThroughSi) {
  const AccelCalibration a = odd_accel();
  for (int axis = 0; axis < 3; ++axis) {
    for (int c = 1; c <= 1022; ++c) {
      const Counts back = accel_to_counts(a, axis, accel_to_si(a, axis, c));
      ASSERT_EQ(back.value, c);
      ASSERT_FALSE(back.clipped);
    }
  }
  Generator gen(12);
  for (int i = 0; i < 20000; ++i) {
    const int axis = i % 3;
    const double f = (2.0 * math::uniform01(gen) - 1.0) * 45.0;
    const Counts c = accel_to_counts(a, axis, f);
    ASSERT_LE(std::fabs(accel_to_si(a, axis, c.value) - f), 0.5 * a.scale_m_s2_per_count[0] * (1.0 + 1e-12));
  }
}

TEST(CalibrationAdc, RestAndLevelReadsMinusOneHundredCountsOnZ) {
  // App. C: 1 g = 100 counts; (8-1) at rest and level f = [0, 0, -g].
  const AccelCalibration a;
  const Eigen::Vector3d f = math::specific_force_at_rest(0.0, 0.0, a.gravity_m_s2);
  EXPECT_EQ(accel_to_counts(a, 0, f(0)).value, 512);
  EXPECT_EQ(accel_to_counts(a, 1, f(1)).value, 512);
  EXPECT_EQ(accel_to_counts(a, 2, f(2)).value, 412);
  // Nose up 30 deg: A_x = g sin(theta) = +50 counts (8-1a).
  const Eigen::Vector3d up = math::specific_force_at_rest(0.0, std::asin(0.5), a.gravity_m_s2);
  EXPECT_EQ(accel_to_counts(a, 0, up(0)).value, 562);
}

TEST(CalibrationAdc, EveryIrCountRoundTripsThroughDistanceForBothTypes) {
  const IrCalibration ir;
  for (const IrTypeParams& t : ir.types) {
    for (int c = 1; c <= 1023; ++c) {
      const std::optional<double> d = ir_counts_to_distance(t.curve, c);
      ASSERT_TRUE(d.has_value());
      const Counts back = ir_distance_to_counts(t.curve, *d);
      ASSERT_EQ(back.value, c);
      ASSERT_FALSE(back.clipped);
    }
    EXPECT_FALSE(ir_counts_to_distance(t.curve, 0.0).has_value());
    EXPECT_FALSE(ir_counts_to_distance(t.curve, -3.0).has_value());
  }
}

TEST(CalibrationAdc, IrDistanceRoundTripsWithinHalfACountOverTheSensorRange) {
  const IrCalibration ir;
  Generator gen(13);
  for (const IrTypeParams& t : ir.types) {
    for (int i = 0; i < 20000; ++i) {
      const double d = t.min_range_m + (t.max_range_m - t.min_range_m) * math::uniform01(gen);
      const Counts c = ir_distance_to_counts(t.curve, d);
      ASSERT_FALSE(c.clipped);
      ASSERT_GT(c.value, 100);  // the whole usable range lies well inside 10 bits
      const double back = *ir_counts_to_distance(t.curve, c.value);
      // Half a count is a / (2 c^2) metres of range.
      const double half_count_m = t.curve.a_count_m / (2.0 * (c.value - 0.5) * (c.value - 0.5));
      ASSERT_LE(std::fabs(back - d), half_count_m);
    }
    // At and behind the curve's pole: the top rail, clipped.
    EXPECT_EQ(ir_distance_to_counts(t.curve, t.curve.b_m).value, 1023);
    EXPECT_TRUE(ir_distance_to_counts(t.curve, t.curve.b_m - 0.1).clipped);
    EXPECT_TRUE(ir_distance_to_counts(t.curve, 0.01).clipped);
  }
}

TEST(CalibrationAdc, PrintedFormOf9_1GivesNoPhysicalDistanceWithAppendixCCoefficients) {
  // The thesis prints IR_m = 1 / (a IR) + b. With App. C a and b and any 10-bit count that is
  // negative or micrometres; the corrected a / IR + b maps the usable counts onto table 7-2.
  const IrCalibration ir;
  for (const IrTypeParams& t : ir.types) {
    for (int c = 1; c <= 1023; ++c) {
      ASSERT_LT(1.0 / (t.curve.a_count_m * c) + t.curve.b_m, 0.01);
    }
    const int c_near = ir_distance_to_counts(t.curve, t.min_range_m).value;
    const int c_far = ir_distance_to_counts(t.curve, t.max_range_m).value;
    EXPECT_GT(c_near, c_far);  // counts fall with distance
    EXPECT_LT(c_near, 1023);
    EXPECT_GT(c_far, 100);
  }
}

TEST(CalibrationAdc, MagnetometerRoundTripsWithTheThrottleEffect) {
  const MagCalibration m;
  Generator gen(14);
  double worst_corrected = 0.0;
  double worst_uncorrected_at_full = 0.0;
  for (int i = 0; i < 5000; ++i) {
    Eigen::Vector3d v(math::standard_normal(gen), math::standard_normal(gen), math::standard_normal(gen));
    v.normalize();
    const double u = math::uniform01(gen);
    const MagCounts c = mag_to_counts(m, v, u);
    ASSERT_FALSE(c.any_clipped());
    const Eigen::Vector3d counts(c.value[0], c.value[1], c.value[2]);
    const Eigen::Vector3d back = *normalised(mag_corrected_counts(m, counts, u));
    worst_corrected = std::max(worst_corrected, std::acos(std::clamp(back.dot(v), -1.0, 1.0)));
    // Counts -> corrected -> counts is exact.
    const Eigen::Vector3d again = mag_corrected_counts(m, counts, u) + throttle_effect_counts(m, u);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(std::nearbyint(again(k)), counts(k));
    if (i < 200) {
      const MagCounts full = mag_to_counts(m, v, 1.0);
      const Eigen::Vector3d raw(full.value[0], full.value[1], full.value[2]);
      worst_uncorrected_at_full = std::max(worst_uncorrected_at_full, std::acos(std::clamp(raw.normalized().dot(v), -1.0, 1.0)));
    }
  }
  // Quantisation only: half a count on each axis of a 2000-count field.
  EXPECT_LT(worst_corrected, 0.5 * std::sqrt(3.0) / m.field_counts * 1.01);
  // Uncorrected, full throttle moves the field direction by degrees (|delta(1)| ~ 150 counts).
  EXPECT_GT(worst_uncorrected_at_full, math::deg_to_rad(3.0));
}

TEST(CalibrationAdc, ThrottlePolynomialIsC2USquaredPlusC1UPlusC0) {
  const MagCalibration m;
  for (double u : {0.0, 0.25, 0.5, 1.0}) {
    for (int k = 0; k < 3; ++k) {
      const auto& p = m.throttle_poly_counts[static_cast<std::size_t>(k)];
      EXPECT_NEAR(throttle_effect_counts(m, u)(k), p[0] * u * u + p[1] * u + p[2], 1e-12);
    }
  }
  // No correction: counts pass unchanged.
  MagCalibration off = m;
  off.throttle_correction = false;
  const Eigen::Vector3d c(100.0, -200.0, 300.0);
  EXPECT_EQ(mag_corrected_counts(off, c, 0.7), c);
}

TEST(CalibrationAdc, MagnetometerClipsAtTheInt16Rails) {
  MagCalibration m;
  m.field_counts = 32760.0;
  // x: 1.01 * 32760 - 69.1 > 32767; y: -1.01 * 32760 + 35.5 < -32768; z: the effect only.
  const MagCounts c = mag_to_counts(m, Eigen::Vector3d(1.01, -1.01, 0.0), 1.0);
  EXPECT_EQ(c.value[0], 32767);
  EXPECT_TRUE(c.clipped[0]);
  EXPECT_EQ(c.value[1], -32768);
  EXPECT_TRUE(c.clipped[1]);
  EXPECT_FALSE(c.clipped[2]);
  EXPECT_EQ(c.value[2], static_cast<std::int32_t>(std::nearbyint(-125.71 - 3.07 - 3.30)));
  const MagCounts fits = mag_to_counts(m, Eigen::Vector3d(0.99, -0.99, 0.0), 1.0);
  EXPECT_FALSE(fits.any_clipped());
}

TEST(CalibrationAdc, EveryBatteryCountAndRcTickRoundTrips) {
  const BatteryCalibration b;
  for (int c = 0; c <= 1023; ++c) ASSERT_EQ(battery_to_counts(b, battery_to_volts(b, c)).value, c);
  const RcCalibration rc;
  for (int t = 2000; t <= 4000; ++t) {
    const Counts back = throttle_to_rc_ticks(rc, rc_ticks_to_throttle(rc, t));
    ASSERT_EQ(back.value, t);
    ASSERT_FALSE(back.clipped);
    const Counts stick = stick_to_rc_ticks(rc, rc_ticks_to_stick(rc, t));
    ASSERT_EQ(stick.value, t);
  }
  EXPECT_EQ(rc_ticks_to_throttle(rc, 1500.0), 0.0);  // saturated below the stick's bottom
  EXPECT_EQ(rc_ticks_to_throttle(rc, 4500.0), 1.0);
  EXPECT_TRUE(throttle_to_rc_ticks(rc, 1.2).clipped);
  EXPECT_DOUBLE_EQ(rc_ticks_to_pulse_s(rc, 3000.0), 1.5e-3);
}

// Every sensor through the whole ground path: SI -> to_raw_counts -> StreamCalibrator -> SI.
TEST(CalibrationAdc, WholePackRoundTripsThroughTheCalibrator) {
  CalibrationConfig cfg;
  cfg.gyro = odd_gyro();
  cfg.accelerometer = odd_accel();
  cfg.static_segment.mode = StaticMode::kNone;
  for (IrTypeParams& t : cfg.ir.types) {
    t.max_window = 1;  // no preprocessing: a pure round trip
    t.median_window = 1;
  }
  cfg.ir.downward_pair = false;
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  StreamCalibrator cal(cfg);
  Generator gen(15);
  for (int k = 0; k < 3000; ++k) {
    SiSample si;
    si.rate_body_rad_s = Eigen::Vector3d(math::standard_normal(gen), math::standard_normal(gen), math::standard_normal(gen)) * 2.0;
    si.specific_force_body_m_s2 =
        Eigen::Vector3d(math::standard_normal(gen), math::standard_normal(gen), -9.8 + math::standard_normal(gen)) * 1.0;
    Eigen::Vector3d m(math::standard_normal(gen), math::standard_normal(gen), math::standard_normal(gen));
    si.mag_body = m.normalized();
    for (auto& d : si.ir_distance_m) d = 1.2 + 4.0 * math::uniform01(gen);
    si.throttle = math::uniform01(gen);
    si.battery_v = 11.1;
    si.sticks = std::array<double, 3>{0.1, -0.2, 0.3};
    const RawCounts rc = to_raw_counts(si, cfg);
    ASSERT_EQ(rc.present_mask, telemetry::PackRecord::kFullMask);
    ASSERT_EQ(rc.clipped_mask, 0U);
    const std::optional<records::SensorSample> row = cal.push(test::raw_sample(test::pack_time_us(k), rc));
    ASSERT_TRUE(row.has_value());
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::size_t>(a);
      ASSERT_NEAR(test::cells(*row)[test::kGyroXCol + i], (*si.rate_body_rad_s)(a), 0.5 * cfg.gyro.scale_rad_s_per_count[i] + 1e-12);
      ASSERT_NEAR(test::cells(*row)[test::kAccXCol + i], (*si.specific_force_body_m_s2)(a),
                  0.5 * cfg.accelerometer.scale_m_s2_per_count[i] + 1e-12);
      ASSERT_NEAR(test::cells(*row)[test::kMagXCol + i], (*si.mag_body)(a), 1e-3);
    }
    for (int c = 0; c < kIrChannelCount; ++c) {
      const auto i = static_cast<std::size_t>(c);
      const double d = *si.ir_distance_m[i];
      const double counts = cfg.ir.types[1].curve.a_count_m / (d - cfg.ir.types[1].curve.b_m);
      ASSERT_NEAR(test::cells(*row)[test::kIrX1Col + i], d, 905.65 / (2.0 * (counts - 0.5) * (counts - 0.5)));
    }
  }
  EXPECT_EQ(cal.counters().faulty_samples(), 0U);
  EXPECT_EQ(cal.counters().gyro.ok, 3000U);
  EXPECT_EQ(cal.counters().magnetometer.ok, 3000U);
}

}  // namespace
}  // namespace quadnav::calibration
