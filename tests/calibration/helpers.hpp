#pragma once
// Shared helpers of the calibration tests: downlink timing and raw samples from counts.

#include <cmath>
#include <cstdint>
#include <array>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::calibration::test {

inline constexpr double kDownlinkHz = 100.8065;  // 8-1

/// Time of downlink pack k, as telemetry::PackAssembler stamps it.
inline std::int64_t pack_time_us(std::int64_t k) {
  return static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e6 / kDownlinkHz));
}

inline RawSample raw_sample(std::int64_t time_us, const RawCounts& c) {
  RawSample s;
  s.time_us = time_us;
  for (int a = 0; a < static_cast<int>(kAddressCount); ++a) {
    s.value[static_cast<std::size_t>(a)] =
        c.has(a) ? static_cast<double>(c.value[static_cast<std::size_t>(a)]) : std::numeric_limits<double>::quiet_NaN();
  }
  return s;
}

/// A calibrated sample as one flat array in sensors.csv's column order after t_s (NaN = empty
/// cell): gyro x y z, acc x y z, mag x y z, IR X1 ... Z2. Indices for the tests' checks.
enum Cell : std::size_t {
  kGyroXCol = 0, kGyroYCol, kGyroZCol, kAccXCol, kAccYCol, kAccZCol, kMagXCol, kMagYCol, kMagZCol,
  kIrX1Col, kIrX2Col, kIrY1Col, kIrY2Col, kIrZ1Col, kIrZ2Col, kCellCount
};
inline std::array<double, kCellCount> cells(const records::SensorSample& s) {
  std::array<double, kCellCount> c{};
  c.fill(std::numeric_limits<double>::quiet_NaN());
  const auto put = [&c](std::size_t first, const std::optional<Eigen::Vector3d>& v) {
    if (v) {
      for (int i = 0; i < 3; ++i) c[first + static_cast<std::size_t>(i)] = (*v)(i);
    }
  };
  put(kGyroXCol, s.gyro_rad_s);
  put(kAccXCol, s.acc_m_s2);
  put(kMagXCol, s.mag);
  for (std::size_t k = 0; k < 6; ++k) {
    if (s.ir_m[k]) c[kIrX1Col + k] = *s.ir_m[k];
  }
  return c;
}

inline RawSample empty_sample(std::int64_t time_us) {
  RawSample s;
  s.time_us = time_us;
  s.value.fill(std::numeric_limits<double>::quiet_NaN());
  return s;
}

}  // namespace quadnav::calibration::test
