// Lookup-table trigonometry: every table entry, sin/cos at every binary angle, and atan2 on
// dense grids of angles and magnitudes (10-bit range and beyond) against std::atan2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "quadnav/onboard/trig.hpp"
#include "reference.hpp"

namespace quadnav::onboard {
namespace {

constexpr double kBamPerRad = 32768.0 / test::kPi;

// Smallest difference between two angles in degrees.
double angle_error_deg(int32_t bam, double rad) {
  return std::abs(std::remainder(bam / kBamPerRad - rad, 2.0 * test::kPi)) * test::kDegPerRad;
}

TEST(Trig, TablesHoldTheRoundedFunctionValues) {
  for (int i = 0; i < kSinTableSize; ++i) {
    EXPECT_EQ(sin_table_entry(i), std::lround(16384.0 * std::sin(i * test::kPi / 256.0))) << i;
  }
  for (int i = 0; i < kAtanTableSize; ++i) {
    EXPECT_EQ(atan_table_entry(i), std::lround(std::atan(i / 128.0) * kBamPerRad)) << i;
  }
}

TEST(Trig, SinAndCosAtEveryBinaryAngle) {
  double max_err = 0.0;
  for (int32_t a = -32768; a <= 32767; ++a) {
    const auto bam = static_cast<int16_t>(a);
    const double rad = a / kBamPerRad;
    max_err = std::max(max_err, std::abs(sin_q14(bam) - 16384.0 * std::sin(rad)));
    max_err = std::max(max_err, std::abs(cos_q14(bam) - 16384.0 * std::cos(rad)));
    ASSERT_LE(std::abs(sin_q14(bam)), 16384);
    ASSERT_LE(std::abs(cos_q14(bam)), 16384);
  }
  RecordProperty("sin_cos_max_error_lsb", std::to_string(max_err));
  EXPECT_LE(max_err, 1.5);  // documented bound, LSB of Q14
  EXPECT_EQ(sin_q14(16384), 16384);
  EXPECT_EQ(sin_q14(-16384), -16384);
  EXPECT_EQ(cos_q14(-32768), -16384);
}

TEST(Trig, Atan2OnADenseGridOfAnglesAndMagnitudes) {
  double max_err = 0.0;
  // 0.01-deg steps over the full circle, magnitudes across the 10-bit range and up to int32.
  const double magnitudes[] = {1.5, 3, 7, 20, 50, 100, 200, 300, 511, 700, 1023,
                               4000, 32767, 1e6, 2.1e9};
  for (const double r : magnitudes) {
    for (int i = 0; i < 36000; ++i) {
      const double ang = (i * 0.01 - 180.0) / test::kDegPerRad;
      const double xf = std::nearbyint(r * std::cos(ang));
      const double yf = std::nearbyint(r * std::sin(ang));
      const auto x = static_cast<int32_t>(std::clamp(xf, -2147483647.0, 2147483647.0));
      const auto y = static_cast<int32_t>(std::clamp(yf, -2147483647.0, 2147483647.0));
      if (x == 0 && y == 0) continue;
      const double e = angle_error_deg(atan2_bam(y, x), std::atan2(y, x));
      max_err = std::max(max_err, e);
      ASSERT_LE(e, 0.5) << "x " << x << " y " << y;
    }
  }
  RecordProperty("atan2_max_error_deg", std::to_string(max_err));
  EXPECT_LE(max_err, 0.02);  // the bound documented in trig.hpp
}

TEST(Trig, Atan2ExhaustiveOverSmallIntegersAndAtTheRails) {
  double max_err = 0.0;
  for (int32_t y = -300; y <= 300; ++y) {
    for (int32_t x = -300; x <= 300; ++x) {
      if (x == 0 && y == 0) continue;
      max_err = std::max(max_err, angle_error_deg(atan2_bam(y, x), std::atan2(y, x)));
    }
  }
  EXPECT_LE(max_err, 0.02);
  const int32_t rails[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX};
  for (const int32_t y : rails) {
    for (const int32_t x : rails) {
      if (x == 0 && y == 0) {
        EXPECT_EQ(atan2_bam(0, 0), 0);
        continue;
      }
      EXPECT_LE(angle_error_deg(atan2_bam(y, x), std::atan2(static_cast<double>(y), x)), 0.02)
          << y << " " << x;
    }
  }
  EXPECT_EQ(atan2_bam(0, 5), 0);
  EXPECT_EQ(atan2_bam(5, 0), 16384);
  EXPECT_EQ(atan2_bam(-5, 0), -16384);
  EXPECT_EQ(atan2_bam(0, -5), -32768);  // pi and -pi are the same binary angle
  EXPECT_EQ(atan2_bam(7, 7), 8192);
}

TEST(Trig, Atan2RandomInt32Pairs) {
  std::mt19937_64 rng(99);
  for (int n = 0; n < 200000; ++n) {
    const auto y = static_cast<int32_t>(static_cast<uint32_t>(rng()));
    const int shift = static_cast<int>(rng() % 31);  // all magnitudes
    const auto x = static_cast<int32_t>(static_cast<uint32_t>(rng())) >> shift;
    if (x == 0 && y == 0) continue;
    ASSERT_LE(angle_error_deg(atan2_bam(y, x), std::atan2(static_cast<double>(y), x)), 0.02);
  }
}

}  // namespace
}  // namespace quadnav::onboard
