// The calibration pipeline (calibrate.hpp): static segment, zeros, magnetometer throttle
// correction, IR fusion and lever arms, faulty samples, raw.csv input, determinism.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/calibration/ir_signal.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/telemetry/raw_log.hpp"

namespace quadnav::calibration {
namespace {

using telemetry::kAccX;
using telemetry::kGyroX;

constexpr double kG = 9.8065;

// Raw gyro/accelerometer counts: still in [still_from_s, still_to_s), turning elsewhere.
RawLog planted_log(double duration_s, double still_from_s, double still_to_s, std::uint64_t seed,
                   const std::array<double, 3>& gyro_zero = {507.3, 519.6, 498.2}) {
  Generator gen(seed);
  RawLog log;
  const auto packs = static_cast<std::int64_t>(duration_s * test::kDownlinkHz);
  for (std::int64_t k = 0; k < packs; ++k) {
    RawSample s = test::empty_sample(test::pack_time_us(k));
    const double t = static_cast<double>(s.time_us) * 1e-6;
    const bool still = t >= still_from_s && t < still_to_s;
    for (int a = 0; a < 3; ++a) {
      // Moving: at least 5 counts off the zero, so any window that touches motion is not still.
      const double motion = still ? 0.0 : 25.0 + 20.0 * std::sin(2.0 * std::numbers::pi * 0.7 * t + a);
      s.value[static_cast<std::size_t>(kGyroX + a)] =
          std::nearbyint(gyro_zero[static_cast<std::size_t>(a)] + motion + 0.5 * math::standard_normal(gen));
      s.value[static_cast<std::size_t>(kAccX + a)] = std::nearbyint((a == 2 ? 412.0 : 512.0) + 0.5 * math::standard_normal(gen));
    }
    log.samples.push_back(s);
  }
  return log;
}

TEST(CalibrationStatic, DetectsAPlantedSegment) {
  const RawLog log = planted_log(20.0, 5.0, 12.0, 51);
  StaticSegmentConfig cfg;
  const std::optional<StaticSegment> seg = detect_static_segment(log, cfg);
  ASSERT_TRUE(seg.has_value());
  EXPECT_TRUE(seg->detected);
  const double period_us = 1e6 / test::kDownlinkHz;
  EXPECT_NEAR(static_cast<double>(seg->start_us), 5.0e6, period_us);
  EXPECT_NEAR(static_cast<double>(seg->end_us), 12.0e6, period_us);
  // Its mean is the zero, to the noise's standard error (0.5 / sqrt(700)).
  const std::array<double, 3> zero{507.3, 519.6, 498.2};
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_NEAR(seg->gyro_mean_counts[a], zero[a], 0.08);
    EXPECT_LT(seg->gyro_std_counts[a], 0.8);
  }
  // Capped duration.
  cfg.max_duration_s = 3.0;
  const std::optional<StaticSegment> capped = detect_static_segment(log, cfg);
  ASSERT_TRUE(capped.has_value());
  EXPECT_NEAR(static_cast<double>(capped->start_us), 5.0e6, period_us);
  EXPECT_LE(static_cast<double>(capped->end_us - capped->start_us), 3.0e6);
  EXPECT_GT(static_cast<double>(capped->end_us - capped->start_us), 2.9e6);
}

TEST(CalibrationStatic, ShortOrMissingStillnessIsNotASegment) {
  // 0.8 s of stillness is shorter than the 1 s window.
  const RawLog short_still = planted_log(10.0, 4.0, 4.8, 52);
  EXPECT_FALSE(detect_static_segment(short_still, StaticSegmentConfig{}).has_value());
  try {
    (void)calibrate(short_still, CalibrationConfig{});
    FAIL() << "expected an InputError";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.key(), "static_segment.mode");
  }
  // A given range works where detection cannot; an empty range is an error.
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kRange;
  cfg.static_segment.t_start_s = 4.05;
  cfg.static_segment.t_end_s = 4.75;
  const CalibrationResult r = calibrate(short_still, cfg);
  ASSERT_TRUE(r.segment.has_value());
  EXPECT_FALSE(r.segment->detected);
  EXPECT_NEAR(r.applied.gyro.zero_counts[0], 507.3, 0.2);
  cfg.static_segment.t_start_s = 100.0;
  cfg.static_segment.t_end_s = 101.0;
  EXPECT_THROW((void)calibrate(short_still, cfg), io::InputError);
}

TEST(CalibrationStatic, AGapInTheSamplesBreaksAWindow) {
  RawLog log = planted_log(20.0, 5.0, 12.0, 53);
  // Drop 0.3 s of packs in the middle of the still part: two still runs of 3.4 and 3.3 s remain.
  std::erase_if(log.samples, [](const RawSample& s) { return s.time_us > 8'400'000 && s.time_us < 8'700'000; });
  const std::optional<StaticSegment> seg = detect_static_segment(log, StaticSegmentConfig{});
  ASSERT_TRUE(seg.has_value());
  EXPECT_NEAR(static_cast<double>(seg->start_us), 5.0e6, 1e4);
  EXPECT_LT(seg->end_us, 8'400'001);
}

// A flight of SI values through to_raw_counts with off-nominal "true" zeros.
struct Flight {
  RawLog log;
  std::vector<SiSample> si;
  CalibrationConfig truth;  // the zeros the counts were made with
};

Flight make_flight(double duration_s, double still_s, std::uint64_t seed) {
  Flight f;
  f.truth.gyro.zero_counts = {505.3, 518.6, 497.2};
  f.truth.accelerometer.zero_counts = {509.4, 515.8, 506.1};
  f.truth.ir.downward_pair = false;
  f.truth.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  Generator gen(seed);
  const auto packs = static_cast<std::int64_t>(duration_s * test::kDownlinkHz);
  for (std::int64_t k = 0; k < packs; ++k) {
    const std::int64_t t_us = test::pack_time_us(k);
    const double t = static_cast<double>(t_us) * 1e-6;
    const double w = t < still_s ? 0.0 : 1.0;
    SiSample si;
    const double s0 = f.truth.gyro.scale_rad_s_per_count[0];
    Eigen::Vector3d rate(w * 1.0 * std::sin(3.1 * t), w * 0.8 * std::cos(2.3 * t), w * 0.5 * std::sin(1.7 * t));
    Eigen::Vector3d force(w * 2.0 * std::sin(1.3 * t), -w * 1.0 * std::cos(0.9 * t), -kG + w * std::sin(2.1 * t));
    for (int a = 0; a < 3; ++a) {
      rate(a) += 0.5 * s0 * math::standard_normal(gen);
      force(a) += 0.5 * 0.098065 * math::standard_normal(gen);
    }
    si.rate_body_rad_s = rate;
    si.specific_force_body_m_s2 = force;
    si.mag_body = Eigen::Vector3d(0.5, 0.1, 0.86).normalized();
    si.throttle = 0.0;
    for (std::size_t c = 0; c < 6; ++c) si.ir_distance_m[c] = 1.5 + 0.2 * static_cast<double>(c);
    f.si.push_back(si);
    f.log.samples.push_back(test::raw_sample(t_us, to_raw_counts(si, f.truth)));
  }
  return f;
}

TEST(CalibrationPipeline, RecoversZerosFromTheStaticSegmentAndScalesToSi) {
  const Flight f = make_flight(12.0, 3.0, 61);
  CalibrationConfig cfg;  // nominal zeros 512: the static segment must replace them
  cfg.ir.downward_pair = false;
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  const CalibrationResult r = calibrate(f.log, cfg);
  ASSERT_TRUE(r.segment.has_value());
  EXPECT_TRUE(r.segment->detected);
  EXPECT_LT(r.segment->start_us, 100'000);
  EXPECT_GT(r.segment->end_us, 2'800'000);
  EXPECT_LE(r.segment->end_us, 3'000'000);
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_NEAR(r.applied.gyro.zero_counts[a], f.truth.gyro.zero_counts[a], 0.1) << a;
    EXPECT_NEAR(r.applied.accelerometer.zero_counts[a], f.truth.accelerometer.zero_counts[a], 0.1) << a;
  }
  // Every row back in SI: half a step of quantisation + the zero's error + the noise we added.
  ASSERT_EQ(r.rows.size(), f.si.size());
  double worst_gyro = 0.0;
  double worst_acc = 0.0;
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const auto ia = static_cast<std::size_t>(a);
      const double eg = (test::cells(r.rows[i])[test::kGyroXCol + ia] - (*f.si[i].rate_body_rad_s)(a)) / r.applied.gyro.scale_rad_s_per_count[ia];
      const double ea = (test::cells(r.rows[i])[test::kAccXCol + ia] - (*f.si[i].specific_force_body_m_s2)(a)) / 0.098065;
      worst_gyro = std::max(worst_gyro, std::fabs(eg));
      worst_acc = std::max(worst_acc, std::fabs(ea));
    }
  }
  EXPECT_LT(worst_gyro, 0.5 + 0.1 + 1e-9);  // in counts
  EXPECT_LT(worst_acc, 0.5 + 0.1 + 1e-9);
  // At rest the accelerometer reads -g on z (8-1).
  double mean_z = 0.0;
  int n = 0;
  for (const records::SensorSample& row : r.rows) {
    if (row.time_us > 2'500'000) break;
    mean_z += test::cells(row)[test::kAccZCol];
    ++n;
  }
  EXPECT_NEAR(mean_z / n, -kG, 0.02);
}

TEST(CalibrationPipeline, AStaticSegmentWithATiltRemovesItsSpecificForce) {
  // Standing nose-up 10 deg: the zero must not absorb g sin(theta) (8-1).
  CalibrationConfig truth;
  truth.accelerometer.zero_counts = {509.4, 515.8, 506.1};
  const double theta = math::deg_to_rad(10.0);
  RawLog log;
  Generator gen(62);
  for (int k = 0; k < 300; ++k) {
    SiSample si;
    si.rate_body_rad_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d f = math::specific_force_at_rest(0.0, theta, kG);
    for (int a = 0; a < 3; ++a) f(a) += 0.05 * math::standard_normal(gen);
    si.specific_force_body_m_s2 = f;
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, truth)));
  }
  CalibrationConfig cfg;
  cfg.static_segment.pitch_rad = theta;
  const CalibrationResult r = calibrate(log, cfg);
  for (std::size_t a = 0; a < 3; ++a) EXPECT_NEAR(r.applied.accelerometer.zero_counts[a], truth.accelerometer.zero_counts[a], 0.1);
  cfg.static_segment.pitch_rad = 0.0;  // wrongly assumed level: x zero off by 100 sin(10 deg) = 17 counts
  const CalibrationResult wrong = calibrate(log, cfg);
  EXPECT_NEAR(wrong.applied.accelerometer.zero_counts[0] - truth.accelerometer.zero_counts[0], 100.0 * std::sin(theta), 0.2);
}

TEST(CalibrationPipeline, ThrottleCorrectionRemovesTheMotorsField) {
  // Vehicle still, throttle ramping 0 -> 1 over 20 s (9-1-3).
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kNone;
  // Mostly across the motors' field (-69, 36, -132 counts at full throttle), so that it turns the vector.
  const Eigen::Vector3d field = Eigen::Vector3d(0.5, 0.8, 0.33).normalized();
  RawLog log;
  const int packs = 2016;
  for (int k = 0; k < packs; ++k) {
    SiSample si;
    si.mag_body = field;
    si.throttle = static_cast<double>(k) / (packs - 1);
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  auto worst_angle = [&](const CalibrationConfig& c) {
    const CalibrationResult r = calibrate(log, c);
    EXPECT_EQ(r.counters.magnetometer.ok, static_cast<std::uint64_t>(packs));
    double worst = 0.0;
    for (const records::SensorSample& row : r.rows) {
      const Eigen::Vector3d m(test::cells(row)[test::kMagXCol], test::cells(row)[test::kMagYCol], test::cells(row)[test::kMagZCol]);
      EXPECT_NEAR(m.norm(), 1.0, 1e-12);  // normalised every sample (9-1-3)
      worst = std::max(worst, std::acos(std::clamp(m.dot(field), -1.0, 1.0)));
    }
    return worst;
  };
  const double corrected = worst_angle(cfg);
  CalibrationConfig off = cfg;
  off.magnetometer.throttle_correction = false;
  const double uncorrected = worst_angle(off);
  std::cout << "[ mag ] worst direction error over a 0..1 throttle ramp: corrected " << math::rad_to_deg(corrected)
            << " deg, uncorrected " << math::rad_to_deg(uncorrected) << " deg\n";
  EXPECT_LT(corrected, math::deg_to_rad(0.05));
  EXPECT_GT(uncorrected, math::deg_to_rad(3.0));
}

TEST(CalibrationPipeline, MagnetometerNeedsARecentThrottleReading) {
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kNone;
  RawLog log;
  for (int k = 0; k < 200; ++k) {
    SiSample si;
    si.mag_body = Eigen::Vector3d(0.0, 0.6, 0.8);
    if (k < 10) si.throttle = 0.3;  // the RC frames stop after 10 packs
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  const CalibrationResult r = calibrate(log, cfg);
  // 0.5 s of age allowed: packs 10..59 still use the last throttle, 60.. are rejected.
  const auto allowed = static_cast<std::uint64_t>(std::floor(0.5 * test::kDownlinkHz)) + 10U;
  EXPECT_NEAR(static_cast<double>(r.counters.magnetometer.ok), static_cast<double>(allowed), 1.0);
  EXPECT_EQ(r.counters.mag_no_throttle, 200U - r.counters.magnetometer.ok);
  cfg.magnetometer.throttle_correction = false;
  EXPECT_EQ(calibrate(log, cfg).counters.magnetometer.ok, 200U);
}

TEST(CalibrationPipeline, FusesTheTwoDownwardSensorsAtOneMetre) {
  CalibrationConfig cfg;  // defaults: z1 GP2Y0A700K0F, z2 GP2Y0A02YK, both down (7-3-6, 9-1-4)
  cfg.static_segment.mode = StaticMode::kNone;
  ASSERT_TRUE(cfg.ir.downward_pair);
  RawLog log;
  std::vector<double> truth;
  const int packs = 6048;  // 60 s, 0.3 -> 2.5 m
  for (int k = 0; k < packs; ++k) {
    const double d = 0.3 + 2.2 * k / (packs - 1.0);
    SiSample si;
    si.ir_distance_m[4] = d;
    si.ir_distance_m[5] = d;
    truth.push_back(d);
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  const CalibrationResult r = calibrate(log, cfg);
  const std::vector<std::string> cols = r.columns.names();
  EXPECT_EQ(std::count(cols.begin(), cols.end(), "ir_z2_m"), 0);
  EXPECT_EQ(std::count(cols.begin(), cols.end(), "ir_z1_m"), 1);
  EXPECT_GT(r.counters.fused_near, 1000U);
  EXPECT_GT(r.counters.fused_far, 1000U);
  std::size_t checked = 0;
  for (const records::SensorSample& row : r.rows) {
    const auto k = static_cast<std::size_t>(std::llround(static_cast<double>(row.time_us) * 1e-6 * test::kDownlinkHz));
    ASSERT_LT(k, truth.size());
    const double z = test::cells(row)[test::kIrZ1Col];
    EXPECT_TRUE(std::isnan(test::cells(row)[test::kIrZ2Col]));
    if (std::isnan(z)) continue;
    ++checked;
    // Quantisation of the sensor in use (a / c^2 per count) plus the windows' lag on the ramp.
    EXPECT_NEAR(z, truth[k], 0.012) << "at " << truth[k] << " m";
  }
  EXPECT_GT(checked, static_cast<std::size_t>(packs - 20));
  // Far sensor clipped below its range (rejected and counted), near sensor out of range above 1.5 m.
  EXPECT_GT(r.counters.address[telemetry::kIrZ1].clipped, 100U);
  EXPECT_GT(r.counters.ir[5].out_of_range, 1000U);

  // Where both are valid, the switch distance decides (9-1-4). Widen both ranges so that both
  // read 0.5..1.4 m, and mark each sensor's output with its own offset to see who was used.
  CalibrationConfig both = cfg;
  both.ir.types[1].min_range_m = 0.5;  // GP2Y0A700K0F
  both.ir.types[1].bias_correction_m = 0.2;
  both.ir.types[0].bias_correction_m = -0.2;  // GP2Y0A02YK
  const CalibrationResult rb = calibrate(log, both);
  std::size_t near_used = 0;
  std::size_t far_used = 0;
  for (const records::SensorSample& row : rb.rows) {
    const auto k = static_cast<std::size_t>(std::llround(static_cast<double>(row.time_us) * 1e-6 * test::kDownlinkHz));
    const double d = truth[k];
    const double z = test::cells(row)[test::kIrZ1Col];
    if (std::isnan(z) || d < 0.9 || d > 1.4) continue;
    if (std::fabs(z - (d - 0.2)) < 0.02) {
      ++near_used;
      EXPECT_LT(z, 1.0);  // the GP2Y0A02YK only below the switch
    } else {
      ASSERT_NEAR(z, d + 0.2, 0.02);
      ++far_used;
      EXPECT_GE(d - 0.2, 1.0 - 0.02);  // ... the GP2Y0A700K0F once the short sensor reads above it
    }
  }
  EXPECT_GT(near_used, 300U);
  EXPECT_GT(far_used, 300U);
}

TEST(CalibrationPipeline, LeverArmsAddTheAppendixCOffsets) {
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kNone;
  cfg.ir.downward_pair = false;
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  RawLog log;
  for (int k = 0; k < 50; ++k) {
    SiSample si;
    for (std::size_t c = 0; c < 6; ++c) si.ir_distance_m[c] = 2.0;
    log.samples.push_back(test::raw_sample(test::pack_time_us(k), to_raw_counts(si, cfg)));
  }
  const CalibrationResult plain = calibrate(log, cfg);
  cfg.ir.lever_arm_correction = true;
  const CalibrationResult cog = calibrate(log, cfg);
  ASSERT_EQ(plain.rows.size(), cog.rows.size());
  const double offsets[6] = {0.04, 0.04, 0.04, 0.04, 0.01, 0.01};  // App. C
  for (std::size_t i = 0; i < plain.rows.size(); ++i) {
    for (std::size_t c = 0; c < 6; ++c) {
      if (std::isnan(test::cells(plain.rows[i])[test::kIrX1Col + c])) continue;
      EXPECT_NEAR(test::cells(cog.rows[i])[test::kIrX1Col + c] - test::cells(plain.rows[i])[test::kIrX1Col + c], offsets[c], 1e-12);
    }
  }
}

std::string csv_line(std::int64_t time_us, const std::array<std::string, kAddressCount>& cells) {
  char t[32];
  std::snprintf(t, sizeof t, "%lld.%06lld", static_cast<long long>(time_us / 1000000), static_cast<long long>(time_us % 1000000));
  std::string s = t;
  for (const std::string& c : cells) s += "," + c;
  return s + "\n";
}

TEST(CalibrationPipeline, FaultySamplesAreRejectedCountedAndTheRunGoesOn) {
  // A still log in raw.csv form, with one fault of each kind planted.
  std::string text;
  {
    const std::vector<std::string> cols = telemetry::raw_csv_columns();
    for (std::size_t i = 0; i < cols.size(); ++i) text += (i ? "," : "") + cols[i];
    text += "\n";
  }
  Generator gen(71);
  const int rows = 300;
  std::int64_t plant_time_us = 0;
  for (int k = 0; k < rows; ++k) {
    std::array<std::string, kAddressCount> cells;
    auto put = [&](int a, double v) { cells[static_cast<std::size_t>(a)] = std::to_string(static_cast<long long>(std::nearbyint(v))); };
    for (int a = 0; a < 3; ++a) {
      put(kGyroX + a, 512.0 + 0.5 * math::standard_normal(gen));
      put(kAccX + a, (a == 2 ? 412.0 : 512.0) + 0.5 * math::standard_normal(gen));
      put(telemetry::kMagX + a, 1000.0 * (a + 1));
    }
    for (int c = 0; c < 6; ++c) put(telemetry::kIrX1 + c, c == 5 ? 300.0 : 400.0);
    put(telemetry::kBattery, 760.0);
    put(telemetry::kRcThrottle, 2000.0);
    for (int c = 0; c < 3; ++c) put(telemetry::kRcRoll + c, 3000.0);
    std::int64_t t = test::pack_time_us(k);
    switch (k) {
      case 150: cells[kAccX] = "1500"; break;                    // outside 10 bits
      case 151: cells[telemetry::kGyroY] = "1023"; break;        // on the rail: clipped
      case 152: cells[telemetry::kMagZ] = "40000"; break;        // outside int16
      case 153: cells[telemetry::kIrX1] = "0"; break;            // rail (and no distance)
      case 154: cells[kGyroX] = "512.5"; break;                  // not an integer
      case 155: cells[telemetry::kAccY] = "nan"; break;          // the CSV reader skips the row
      case 156: t = plant_time_us - 5000; break;                 // time runs backwards
      case 157: cells[telemetry::kGyroZ] = "abc"; break;         // the CSV reader skips the row
      case 158: cells[telemetry::kMagX] = "-32768"; break;       // rail: clipped
      default: break;
    }
    if (k == 154) plant_time_us = t;
    text += csv_line(t, cells);
  }
  const io::CsvTable table = io::parse_csv(text, "planted.csv");
  const RawLog log = raw_log_from_table(table);
  EXPECT_EQ(log.unreadable_rows.size(), 2U);
  const CalibrationResult r = calibrate(log, CalibrationConfig{});
  const CalibrationCounters& c = r.counters;
  EXPECT_EQ(c.rows_unreadable, 2U);
  EXPECT_EQ(c.rows_time_not_increasing, 1U);
  EXPECT_EQ(c.rows_in, static_cast<std::uint64_t>(rows - 2));
  EXPECT_EQ(c.address[kAccX].out_of_format, 1U);
  EXPECT_EQ(c.address[telemetry::kGyroY].clipped, 1U);
  EXPECT_EQ(c.address[telemetry::kMagZ].out_of_format, 1U);
  EXPECT_EQ(c.address[telemetry::kIrX1].clipped, 1U);
  EXPECT_EQ(c.address[kGyroX].out_of_format, 1U);
  EXPECT_EQ(c.address[telemetry::kMagX].clipped, 1U);
  EXPECT_EQ(c.faulty_samples(), 6U);
  EXPECT_EQ(c.gyro.rejected, 2U);
  EXPECT_EQ(c.accelerometer.rejected, 1U);
  EXPECT_EQ(c.magnetometer.rejected, 2U);
  // Every other row is written, and every other sensor of a faulty row is kept.
  EXPECT_EQ(r.rows.size(), static_cast<std::size_t>(rows - 3));
  const auto t150 = static_cast<std::uint64_t>(test::pack_time_us(150));
  const auto it = std::find_if(r.rows.begin(), r.rows.end(), [&](const records::SensorSample& row) { return row.time_us == t150; });
  ASSERT_NE(it, r.rows.end());
  EXPECT_TRUE(std::isnan(test::cells(*it)[test::kAccXCol]) && std::isnan(test::cells(*it)[test::kAccYCol]) && std::isnan(test::cells(*it)[test::kAccZCol]));
  EXPECT_FALSE(std::isnan(test::cells(*it)[test::kGyroXCol]));
  EXPECT_FALSE(std::isnan(test::cells(*it)[test::kMagXCol]));
  // Rows after the faults are still calibrated.
  EXPECT_FALSE(std::isnan(test::cells(r.rows.back())[test::kGyroZCol]));
  EXPECT_FALSE(std::isnan(test::cells(r.rows.back())[test::kIrX1Col]));
  const std::string json = calibration_summary_json(r).str(2);
  EXPECT_NE(json.find("\"faulty_samples\": 6"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rows_time_not_increasing\": 1"), std::string::npos);
}

TEST(CalibrationPipeline, RawCsvWrittenByTelemetryReadsBackLikeTheRecords) {
  std::vector<telemetry::PackRecord> records;
  Generator gen(81);
  for (std::uint64_t k = 0; k < 500; ++k) {
    telemetry::PackRecord r;
    r.pack_index = k;
    r.time_us = test::pack_time_us(static_cast<std::int64_t>(k));
    r.t_s = static_cast<double>(k) / test::kDownlinkHz;
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      if (math::uniform01(gen) < 0.05) continue;  // some addresses missing
      const telemetry::DataFormat fmt = telemetry::address_format(a);
      const double lo = telemetry::format_min(fmt);
      const double hi = telemetry::format_max(fmt);
      r.values[a] = static_cast<std::int32_t>(lo + std::floor((hi - lo + 1.0) * math::uniform01(gen)));
      r.present_mask |= 1U << a;
    }
    records.push_back(r);
  }
  std::ostringstream out;
  telemetry::write_raw_csv(out, records);
  const RawLog from_csv = raw_log_from_table(io::parse_csv(out.str(), "raw.csv"));
  const RawLog from_records = raw_log_from_records(records);
  ASSERT_EQ(from_csv.samples.size(), from_records.samples.size());
  EXPECT_TRUE(from_csv.missing_columns.empty());
  EXPECT_TRUE(from_csv.ignored_columns.empty());
  for (std::size_t i = 0; i < from_csv.samples.size(); ++i) {
    ASSERT_EQ(from_csv.samples[i].time_us, from_records.samples[i].time_us);
    for (std::size_t a = 0; a < kAddressCount; ++a) {
      const double x = from_csv.samples[i].value[a];
      const double y = from_records.samples[i].value[a];
      ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << i << " " << a;
    }
  }
  // No t_s column: an error naming it.
  try {
    (void)raw_log_from_table(io::parse_csv("acc_x,acc_y\n1,2\n", "bad.csv"));
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.key(), "t_s");
    EXPECT_EQ(e.file(), "bad.csv");
  }
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(CalibrationPipeline, IsDeterministicAndWritesSensorsCsvThatReadsBack) {
  const Flight f = make_flight(8.0, 2.0, 91);
  CalibrationConfig cfg;
  cfg.ir.downward_pair = false;
  cfg.ir.channel_type[5] = IrType::kGp2y0a700k0f;
  const CalibrationResult a = calibrate(f.log, cfg);
  const CalibrationResult b = calibrate(f.log, cfg);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  EXPECT_TRUE(a.rows == b.rows);
  EXPECT_TRUE(a.counters == b.counters);
  const std::filesystem::path dir = std::filesystem::path(QUADNAV_BINARY_DIR) / "calibration_test_out";
  std::filesystem::create_directories(dir);
  const std::string pa = (dir / "a_sensors.csv").string();
  const std::string pb = (dir / "b_sensors.csv").string();
  write_sensors_csv(pa, a);
  write_sensors_csv(pb, b);
  const std::string ta = read_file(pa);
  EXPECT_FALSE(ta.empty());
  EXPECT_EQ(ta, read_file(pb));
  // Reads back to the same doubles (shortest round-trip text), with the design's column names.
  const io::CsvTable t = io::read_csv(pa);
  EXPECT_EQ(t.columns, a.columns.names());
  EXPECT_EQ(t.columns.front(), "t_s");
  EXPECT_TRUE(t.skipped.empty());
  ASSERT_EQ(t.rows.size(), a.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); i += 97) {
    EXPECT_EQ(t.rows[i][0], math::to_seconds(a.rows[i].time_us));
    for (std::size_t c = 0; c < test::kCellCount; ++c) {
      const double v = test::cells(a.rows[i])[c];
      const double w = t.rows[i][c + 1];
      EXPECT_TRUE((std::isnan(v) && std::isnan(w)) || v == w);
    }
  }
  write_calibration_summary((dir / "calibration.json").string(), a);
  EXPECT_NE(read_file((dir / "calibration.json").string()).find("\"static_segment\""), std::string::npos);
}

TEST(CalibrationPipeline, CalibrateFilesRunsTheWholeCommand) {
  const Flight f = make_flight(6.0, 2.0, 92);
  const std::filesystem::path dir = std::filesystem::path(QUADNAV_BINARY_DIR) / "calibration_test_files";
  std::filesystem::create_directories(dir);
  std::vector<telemetry::PackRecord> records;
  for (const RawSample& s : f.log.samples) {
    telemetry::PackRecord r;
    r.time_us = s.time_us;
    for (std::uint8_t a = 0; a < kAddressCount; ++a) {
      if (std::isnan(s.value[a])) continue;
      r.values[a] = static_cast<std::int32_t>(s.value[a]);
      r.present_mask |= 1U << a;
    }
    records.push_back(r);
  }
  const std::string raw = (dir / "raw.csv").string();
  {
    std::ofstream out(raw, std::ios::binary);
    telemetry::write_raw_csv(out, records);
  }
  const std::string calib = (dir / "calib.yaml").string();
  {
    std::ofstream y(calib);
    y << "ir:\n  downward_pair: false\n  types:\n    z2: gp2y0a700k0f\n";
  }
  const CalibrationResult r = calibrate_files(raw, calib, dir.string());
  EXPECT_EQ(r.rows.size(), f.log.samples.size());
  EXPECT_TRUE(std::filesystem::exists(dir / "sensors.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "calibration.json"));
  EXPECT_EQ(io::read_csv((dir / "sensors.csv").string()).columns.size(), 16U);
  // The log's metadata: what calibrate knows of the setup (docs/log-format.md).
  const records::LogMetadata meta = records::read_metadata((dir / "meta.yaml").string());
  EXPECT_EQ(meta.source.tool, "quadnav calibrate");
  ASSERT_EQ(meta.source.inputs.size(), 2u);
  EXPECT_EQ(meta.source.inputs[0], raw);
  ASSERT_TRUE(meta.room.has_value());
  EXPECT_EQ(meta.room->x_room_m, app_c_room().x_room_m);  // the calibration's room
  EXPECT_EQ(meta.ir_mask(), 0x3F);                        // no downward pair here: Z2 looks up
  ASSERT_TRUE(meta.gyro.rate_hz.has_value());
  EXPECT_NEAR(*meta.gyro.rate_hz, test::kDownlinkHz, 0.5);  // from the packs' times
  EXPECT_EQ(meta.ir[5]->type, "GP2Y0A700K0F");
  EXPECT_THROW((void)calibrate_files((dir / "missing.csv").string(), "", dir.string()), io::InputError);
}

TEST(CalibrationFaults, AValueThatIsNotFiniteIsRejectedNeverWritten) {
  // The loader's ranges keep every product finite (scale_rad_s_per_count within [-1, 1]); a
  // config built in code can still overflow: the triad is rejected and counted instead.
  CalibrationConfig cfg;
  cfg.static_segment.mode = StaticMode::kNone;
  cfg.gyro.scale_rad_s_per_count = {1e308, 1e308, 1e308};
  cfg.accelerometer.scale_m_s2_per_count = {-1e308, 1e308, 1e308};
  StreamCalibrator cal(cfg);
  RawSample s = test::empty_sample(0);
  for (int a = 0; a < 3; ++a) {
    s.value[static_cast<std::size_t>(kGyroX + a)] = 900.0;  // hundreds of counts off the zero
    s.value[static_cast<std::size_t>(kAccX + a)] = 900.0;
  }
  const std::optional<records::SensorSample> row = cal.push(s);
  ASSERT_TRUE(row.has_value());
  EXPECT_FALSE(row->gyro_rad_s.has_value());
  EXPECT_FALSE(row->acc_m_s2.has_value());
  EXPECT_EQ(cal.counters().gyro.rejected, 1U);
  EXPECT_EQ(cal.counters().accelerometer.rejected, 1U);
  EXPECT_EQ(cal.counters().gyro.ok, 0U);
}

TEST(CalibrationFaults, ScalesThatWouldOverflowAreInputErrors) {
  try {
    load_calibration_config_string("gyro:\n  scale_rad_s_per_count: [0.03, 1e308, 0.03]\n", "c.yaml");
    FAIL() << "no InputError";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.key(), "gyro.scale_rad_s_per_count[1]");
  }
  EXPECT_THROW(load_calibration_config_string("accelerometer:\n  scale_m_s2_per_count: [0.1, 0.1, 11]\n", "c.yaml"),
               io::InputError);
  EXPECT_THROW(load_calibration_config_string("ir:\n  gp2y0a700k0f: {update_rate_hz: 1e-300}\n", "c.yaml"),
               io::InputError);
  EXPECT_NO_THROW(load_calibration_config_string("gyro:\n  scale_rad_s_per_count: [1, -1, 0.5]\n", "c.yaml"));
}

}  // namespace
}  // namespace quadnav::calibration
