// Reading sensors.csv: faulty rows are skipped, counted and reported; nothing usable is an error.

#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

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

}  // namespace
}  // namespace quadnav::replay
