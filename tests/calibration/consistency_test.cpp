// The App. C numbers of the calibration module against the other modules that carry them:
// onboard/host_scaling.hpp (the onboard engineer's SI -> ADC conversion), onboard SensorZero,
// and sensors/imu.hpp (the bit sizes of the sensor models). docs/calibration.md, "Consistency".

#include <gtest/gtest.h>

#include <cmath>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibration_config.hpp"
#include "quadnav/calibration/ir_signal.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/onboard/flight_slot.hpp"
#include "quadnav/onboard/host_scaling.hpp"
#include "quadnav/sensors/imu.hpp"

namespace quadnav::calibration {
namespace {

TEST(CalibrationConsistency, ScaleFactorsEqualTheOnboardHostScaling) {
  const onboard::host::AppCScale host;
  const CalibrationConfig c;
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[0], host.gyro_x_rad_s_per_count);
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[1], host.gyro_y_rad_s_per_count);
  EXPECT_DOUBLE_EQ(c.gyro.scale_rad_s_per_count[2], host.gyro_z_rad_s_per_count);
  for (double s : c.accelerometer.scale_m_s2_per_count) EXPECT_DOUBLE_EQ(s, host.acc_m_s2_per_count);
  EXPECT_DOUBLE_EQ(c.accelerometer.gravity_m_s2, host.gravity_m_s2);
  const onboard::SensorZero zero;
  EXPECT_EQ(c.gyro.zero_counts[0], zero.gyro_x);
  EXPECT_EQ(c.gyro.zero_counts[1], zero.gyro_y);
  EXPECT_EQ(c.gyro.zero_counts[2], zero.gyro_z);
  EXPECT_EQ(c.accelerometer.zero_counts[0], zero.acc_x);
  EXPECT_EQ(c.accelerometer.zero_counts[1], zero.acc_y);
}

TEST(CalibrationConsistency, CountsEqualTheOnboardSiToAdcConversion) {
  const onboard::host::AppCScale host;
  Generator gen(1);
  for (int i = 0; i < 200000; ++i) {
    const double s = i % 2 == 0 ? host.gyro_x_rad_s_per_count : host.acc_m_s2_per_count;
    const auto zero = static_cast<std::uint16_t>(400 + i % 200);
    // Includes values beyond both rails and exact half-count ties.
    double v = (2.0 * math::uniform01(gen) - 1.0) * 700.0 * s;
    if (i % 7 == 0) v = (std::floor(v / s) + 0.5) * s;
    const Counts mine = linear_to_counts(v, s, zero);
    ASSERT_EQ(mine.value, onboard::host::si_to_adc_counts(v, s, zero)) << v;
  }
}

TEST(CalibrationConsistency, SensorModelBitSizesAgreeWhereTheThesisAgrees) {
  const CalibrationConfig c;
  // The gyro bits of App. A-2 are the App. C factors (written 720/457 * pi/180: equal to 1 ulp).
  EXPECT_NEAR(c.gyro.scale_rad_s_per_count[0], sensors::kGyroBitX_rad_s, 1e-17);
  EXPECT_NEAR(c.gyro.scale_rad_s_per_count[1], sensors::kGyroBitY_rad_s, 1e-17);
  EXPECT_NEAR(c.gyro.scale_rad_s_per_count[2], sensors::kGyroBitZ_rad_s, 1e-17);
  // The accelerometer bit differs: App. A-2 9.81/100 (sensors) vs App. C 9.8065/100 (here), 0.036 %.
  EXPECT_NEAR(sensors::kAccBit_m_s2 / c.accelerometer.scale_m_s2_per_count[0], 9.81 / 9.8065, 1e-15);
  EXPECT_NE(sensors::kAccBit_m_s2, c.accelerometer.scale_m_s2_per_count[0]);
  // And g: App. A-1 9.806 (sensors, vehicle) vs App. C 9.8065 (the calibration's 1 g = 100 counts).
  EXPECT_NEAR(sensors::kGravity_m_s2, c.accelerometer.gravity_m_s2, 5e-4 + 1e-12);
}

}  // namespace
}  // namespace quadnav::calibration
