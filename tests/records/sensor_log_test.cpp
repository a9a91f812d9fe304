// Reading sensors.csv: faulty rows are skipped, counted and reported; nothing usable is an error.

#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

#include <cstdio>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"

namespace quadnav::records {
namespace {

const char* kHeader = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_uT,mag_y_uT,mag_z_uT,ir_x1_m\n";

TEST(SensorLog, SkipsAndCountsBadRowsAndKeepsTheRest) {
  const std::string text = std::string(kHeader) +
                           "0.00,0,0,0,0,0,-9.8,20,0,40,1.5\n"   // line 2 ok
                           "0.01,0,0,0,0,0,-9.8,20,0,40,\n"      // 3 ok, no IR
                           "0.005,0,0,0,0,0,-9.8,20,0,40,\n"     // 4 time goes back
                           "0.02,0,x,0,0,0,-9.8,20,0,40,\n"      // 5 text in a cell
                           "0.03,0,0,nan,0,0,-9.8,20,0,40,\n"    // 6 NaN
                           "0.04,0,0,0,0,0,-9.8,20,0\n"          // 7 missing column
                           "0.05,0,0,0,,0,-9.8,20,0,40,\n"       // 8 partial accelerometer
                           "0.06,0,0,0,0,0,-9.8,20,0,40,1.4\n";  // 9 ok
  const SensorLog log = parse_sensor_log(io::parse_csv(text, "s.csv"));
  ASSERT_EQ(log.rows.size(), 4u);
  EXPECT_EQ(log.rows[0].line, 2u);
  EXPECT_TRUE(log.rows[0].ir_m[0].has_value());
  EXPECT_FALSE(log.rows[1].ir_m[0].has_value());
  EXPECT_FALSE(log.rows[2].acc_m_s2.has_value());  // the partial group is dropped, not guessed
  EXPECT_TRUE(log.rows[2].gyro_rad_s.has_value());
  EXPECT_EQ(log.partial_groups, 1u);
  EXPECT_EQ(log.columns.mag_unit, "uT");
  ASSERT_EQ(log.skipped.size(), 4u);
  EXPECT_EQ(log.skipped[0].line, 4u);
  EXPECT_EQ(log.skipped[1].line, 5u);
  EXPECT_EQ(log.skipped[2].line, 6u);
  EXPECT_EQ(log.skipped[3].line, 7u);
  EXPECT_EQ(log.skipped_time, 1u);
  EXPECT_EQ(log.skipped_unparsable, 3u);
}

TEST(SensorLog, MissingColumnsOrNothingUsableIsAnInputErrorWithFileAndLine) {
  try {
    parse_sensor_log(io::parse_csv("t_s,acc_x_m_s2\n0,1\n", "nogyro.csv"));
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "nogyro.csv");
    EXPECT_EQ(e.key(), "gyro_x_rad_s");
  }
  try {
    parse_sensor_log(io::parse_csv(std::string(kHeader) + "0,a,0,0,0,0,0,0,0,0,0\n0.1,nan,0,0,0,0,0,0,0,0,0\n", "bad.csv"));
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "bad.csv");
    EXPECT_EQ(e.line(), 2u);
    EXPECT_NE(std::string(e.what()).find("no usable sensor row"), std::string::npos);
  }
}

TEST(SensorLog, ValuesBeyondTheFormatsLimitsAreSkippedAndCounted) {
  // One gyro cell of 1e308 once reached the filter and overflowed its covariance (exit 1,
  // "internal error ... non-finite"); each group's limit stops such a row here.
  const std::string text = std::string(kHeader) +
                           "0.00,0,0,0,0,0,-9.8,20,0,40,1.5\n"          // 2 ok
                           "0.01,1e308,0,0,0,0,-9.8,20,0,40,\n"         // 3 gyro
                           "0.02,0,0,-1000,0,0,-9.8,20,0,40,\n"         // 4 ok: the limit itself
                           "0.03,0,0,0,0,0,-1e5,20,0,40,\n"             // 5 accelerometer
                           "0.04,0,0,0,0,0,-9.8,20,0,-2e6,\n"           // 6 magnetometer
                           "0.05,0,0,0,0,0,-9.8,20,0,40,1001\n"         // 7 IR
                           "0.06,0,0,0,0,0,-9.8,20,0,40,1.4\n";         // 8 ok
  const SensorLog log = parse_sensor_log(io::parse_csv(text, "s.csv"));
  ASSERT_EQ(log.rows.size(), 3u);
  EXPECT_EQ(log.rows[1].line, 4u);
  EXPECT_EQ(log.skipped_out_of_range, 4u);
  EXPECT_EQ(log.skipped_unparsable, 0u);
  EXPECT_EQ(log.skipped_time, 0u);
  ASSERT_EQ(log.skipped.size(), 4u);
  EXPECT_EQ(log.skipped[0].line, 3u);
  EXPECT_EQ(log.skipped[0].reason, "column 'gyro_x_rad_s': 1e+308 beyond the limit +-1000 (docs/log-format.md, \"Value limits\")");
  EXPECT_NE(log.skipped[1].reason.find("'acc_z_m_s2': -1e+05 beyond the limit +-10000"), std::string::npos)
      << log.skipped[1].reason;
  EXPECT_NE(log.skipped[2].reason.find("'mag_z_uT'"), std::string::npos) << log.skipped[2].reason;
  EXPECT_NE(log.skipped[3].reason.find("'ir_x1_m': 1001"), std::string::npos) << log.skipped[3].reason;
}

TEST(ReferenceLog, ValuesBeyondTheLimitAreSkippedWithTheirLine) {
  const std::string path = ::testing::TempDir() + "ref_limits.csv";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("t_s,x_m,y_m,z_m,qw,qx,qy,qz\n0,1,2,-1,1,0,0,0\n0.01,1e308,2,-1,1,0,0,0\n0.02,1,2,-1,1,0,-2e6,0\n"
               "0.03,1,2,-1,1,0,0,0\n",
               f);
    std::fclose(f);
  }
  const ReferenceLog log = read_reference_log(path);
  ASSERT_EQ(log.rows.size(), 2u);
  ASSERT_EQ(log.skipped.size(), 2u);
  EXPECT_EQ(log.skipped[0].line, 3u);
  EXPECT_NE(log.skipped[0].reason.find("'x_m': 1e+308 beyond the limit"), std::string::npos) << log.skipped[0].reason;
  EXPECT_EQ(log.skipped[1].line, 4u);
  EXPECT_NE(log.skipped[1].reason.find("'qy'"), std::string::npos) << log.skipped[1].reason;
  std::remove(path.c_str());
}

}  // namespace
}  // namespace quadnav::replay
