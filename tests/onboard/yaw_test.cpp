// Magnetic yaw (8-6)..(8-9): against the double formula on the same integer inputs, and
// against the true heading of a rotated field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "quadnav/onboard/yaw.hpp"
#include "reference.hpp"

namespace quadnav::onboard {
namespace {

constexpr double kBamPerRad = 32768.0 / test::kPi;

double angle_error_deg(int32_t bam, double rad) {
  return std::abs(std::remainder(bam / kBamPerRad - rad, 2.0 * test::kPi)) * test::kDegPerRad;
}

// Body-frame field of a (north, 0, down) earth field at the given attitude.
void body_field(double phi, double th, double psi, double norm, double incl, double m[3]) {
  const double n0 = norm * std::cos(incl) * std::cos(psi);
  const double n1 = -norm * std::cos(incl) * std::sin(psi);
  const double n2 = norm * std::sin(incl);
  const double a0 = std::cos(th) * n0 - std::sin(th) * n2;
  const double a2 = std::sin(th) * n0 + std::cos(th) * n2;
  m[0] = a0;
  m[1] = std::cos(phi) * n1 + std::sin(phi) * a2;
  m[2] = -std::sin(phi) * n1 + std::cos(phi) * a2;
}

TEST(Yaw, TiltCompensatedMatchesTheFormulaAndTheTruth) {
  std::mt19937_64 rng(4);
  double max_formula = 0.0, max_truth = 0.0;
  for (int n = 0; n < 100000; ++n) {
    const double phi = (test::uniform01(rng) - 0.5) * 2.0 * 60.0 / test::kDegPerRad;
    const double th = (test::uniform01(rng) - 0.5) * 2.0 * 60.0 / test::kDegPerRad;
    const double psi = (test::uniform01(rng) - 0.5) * 2.0 * test::kPi;
    const double norm = 2000.0 + 28000.0 * test::uniform01(rng);
    const double incl = (test::uniform01(rng) - 0.5) * 2.0 * 70.0 / test::kDegPerRad;
    double m[3];
    body_field(phi, th, psi, norm, incl, m);
    const auto mx = static_cast<int16_t>(std::lround(m[0]));
    const auto my = static_cast<int16_t>(std::lround(m[1]));
    const auto mz = static_cast<int16_t>(std::lround(m[2]));
    const auto roll_bam = static_cast<int16_t>(std::lround(phi * kBamPerRad));
    const auto pitch_bam = static_cast<int16_t>(std::lround(th * kBamPerRad));
    const int16_t yaw = yaw_tilt_compensated_bam(mx, my, mz, roll_bam, pitch_bam);
    // (8-6)..(8-8) in double on the same integer inputs.
    const double pr = roll_bam / kBamPerRad, pp = pitch_bam / kBamPerRad;
    const double yh = my * std::cos(pr) - mz * std::sin(pr);
    const double xh = mx * std::cos(pp) + my * std::sin(pp) * std::sin(pr) +
                      mz * std::sin(pp) * std::cos(pr);
    max_formula = std::max(max_formula, angle_error_deg(yaw, std::atan2(-yh, xh)));
    max_truth = std::max(max_truth, angle_error_deg(yaw, psi));
  }
  RecordProperty("yaw_tilt_max_error_vs_formula_deg", std::to_string(max_formula));
  EXPECT_LE(max_formula, 0.1);
  EXPECT_LE(max_truth, 0.5);
}

TEST(Yaw, TiltCompensationMattersAndSmallAngleIsExactWhenLevel) {
  // Level: (8-9) equals (8-6) and the truth; tilted with a dipping field it does not.
  double m[3];
  body_field(0.0, 0.0, 1.0, 20000.0, 1.1, m);
  const auto mx = static_cast<int16_t>(std::lround(m[0]));
  const auto my = static_cast<int16_t>(std::lround(m[1]));
  const auto mz = static_cast<int16_t>(std::lround(m[2]));
  EXPECT_LE(angle_error_deg(yaw_small_angle_bam(mx, my), 1.0), 0.05);
  EXPECT_LE(angle_error_deg(yaw_tilt_compensated_bam(mx, my, mz, 0, 0), 1.0), 0.05);
  EXPECT_EQ(yaw_small_angle_bam(mx, my), yaw_tilt_compensated_bam(mx, my, mz, 0, 0));
  const double phi = 20.0 / test::kDegPerRad;
  body_field(phi, 0.0, 1.0, 20000.0, 1.1, m);
  const auto tx = static_cast<int16_t>(std::lround(m[0]));
  const auto ty = static_cast<int16_t>(std::lround(m[1]));
  const auto tz = static_cast<int16_t>(std::lround(m[2]));
  const auto roll_bam = static_cast<int16_t>(std::lround(phi * kBamPerRad));
  EXPECT_LE(angle_error_deg(yaw_tilt_compensated_bam(tx, ty, tz, roll_bam, 0), 1.0), 0.05);
  EXPECT_GE(angle_error_deg(yaw_small_angle_bam(tx, ty), 1.0), 10.0);
}

TEST(Yaw, SmallAngleOverTheCircleAndThe10BitRange) {
  for (int r = 1; r <= 1023; r += 13) {
    for (int i = 0; i < 3600; ++i) {
      const double psi = (i * 0.1 - 180.0) / test::kDegPerRad;
      const auto mx = static_cast<int16_t>(std::lround(r * std::cos(psi)));
      const auto my = static_cast<int16_t>(std::lround(-r * std::sin(psi)));
      if (mx == 0 && my == 0) continue;
      ASSERT_LE(angle_error_deg(yaw_small_angle_bam(mx, my), std::atan2(-my, mx)), 0.02);
    }
  }
}

}  // namespace
}  // namespace quadnav::onboard
