// Inputs found by fuzz/fuzz_sensors_csv (docs/reliability.md, "Findings"), kept as regression tests.

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/csv.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace quadnav::replay {
using records::SensorLog;
using records::parse_sensor_log;
namespace {

// fuzz/corpus/fuzz_sensors_csv/huge_time.csv: t_s * 1e6 beyond the range of llround gave
// 2^63 us (llround's overflow value), so t_s = 1e300 was kept as a row at 9.2e12 s.
TEST(SensorLogFuzzRegression, TimeTooLargeForMicrosecondsIsSkippedNotWrapped) {
  const std::string text =
      "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s\n"
      "0,0,0,0\n"
      "1e300,0,0,0\n"
      "9.3e12,0,0,0\n"
      "8.9e12,0,0,0\n";
  const SensorLog log = parse_sensor_log(io::parse_csv(text, "huge_time.csv"));
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[0].time_us, 0u);
  EXPECT_EQ(log.rows[1].line, 5u);
  EXPECT_EQ(log.rows[1].time_us, 8'900'000'000'000'000'000u);
  ASSERT_EQ(log.skipped.size(), 2u);
  EXPECT_EQ(log.skipped_time, 2u);
  EXPECT_EQ(log.skipped[0].line, 3u);
  EXPECT_EQ(log.skipped[0].reason, "t_s too large");
  EXPECT_EQ(log.skipped[1].line, 4u);
}

}  // namespace
}  // namespace quadnav::replay
