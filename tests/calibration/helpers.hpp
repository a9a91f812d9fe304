#pragma once
// Shared helpers of the calibration tests: downlink timing and raw samples from counts.

#include <cmath>
#include <cstdint>
#include <limits>

#include "quadnav/calibration/adc.hpp"
#include "quadnav/calibration/calibrate.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/statistics.hpp"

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

inline RawSample empty_sample(std::int64_t time_us) {
  RawSample s;
  s.time_us = time_us;
  s.value.fill(std::numeric_limits<double>::quiet_NaN());
  return s;
}

}  // namespace quadnav::calibration::test
