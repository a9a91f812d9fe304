// sim::fly_in_memory gives the same logs as `fly` writing sensors.csv/truth.csv and the replay
// readers reading them back (the CSV writer prints shortest round-trip doubles, so bit for bit).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <unistd.h>

#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::sim {
namespace {

void expect_same(const std::optional<Eigen::Vector3d>& a, const std::optional<Eigen::Vector3d>& b, const char* what,
                 std::size_t row) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what << " row " << row;
  if (a) {
    EXPECT_EQ(*a, *b) << what << " row " << row;
  }
}

TEST(FlightLog, EqualsTheCsvFilesReadBack) {
  Scenario s = default_scenario();
  s.duration_s = 4.0;
  s.seed = 7;
  const auto dir = std::filesystem::temp_directory_path() / ("quadnav_flight_log_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const FlightSummary files = fly(s, dir.string());
  const records::SensorLog csv = records::read_sensor_log((dir / "sensors.csv").string());
  const records::ReferenceLog truth = records::read_reference_log((dir / "truth.csv").string());
  std::filesystem::remove_all(dir);

  const FlightLog mem = fly_in_memory(s);
  EXPECT_EQ(mem.summary.tracking_rms_m, files.tracking_rms_m);
  EXPECT_EQ(mem.summary.sensor_rows, files.sensor_rows);
  EXPECT_EQ(mem.sensors.columns, csv.columns);
  ASSERT_EQ(mem.sensors.rows.size(), csv.rows.size());
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const auto &a = mem.sensors.rows[k], &b = csv.rows[k];
    ASSERT_EQ(a.time_us, b.time_us) << k;
    EXPECT_EQ(a.line, b.line) << k;
    expect_same(a.gyro_rad_s, b.gyro_rad_s, "gyro", k);
    expect_same(a.acc_m_s2, b.acc_m_s2, "acc", k);
    expect_same(a.mag, b.mag, "mag", k);
    EXPECT_EQ(a.ir_m, b.ir_m) << k;
  }
  ASSERT_EQ(mem.truth.rows.size(), truth.rows.size());
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    const auto &a = mem.truth.rows[k], &b = truth.rows[k];
    ASSERT_EQ(a.time_us, b.time_us) << k;
    expect_same(a.position_ned_m, b.position_ned_m, "position", k);
    expect_same(a.velocity_body_m_s, b.velocity_body_m_s, "velocity", k);
    expect_same(a.euler_rad, b.euler_rad, "euler", k);
    expect_same(a.gyro_bias_rad_s, b.gyro_bias_rad_s, "gyro bias", k);
    expect_same(a.acc_bias_m_s2, b.acc_bias_m_s2, "acc bias", k);
    // The reader normalises the quaternion it reads: equal to rounding.
    EXPECT_LT(a.q_ned_body->angularDistance(*b.q_ned_body), 1e-12) << k;
  }
}

TEST(FlightLog, SameSeedSameLogOtherSeedOtherNoise) {
  Scenario s = default_scenario();
  s.duration_s = 1.0;
  const FlightLog a = fly_in_memory(s), b = fly_in_memory(s);
  s.seed += 1;
  const FlightLog c = fly_in_memory(s);
  ASSERT_EQ(a.sensors.rows.size(), b.sensors.rows.size());
  bool differs = false;
  for (std::size_t k = 0; k < a.sensors.rows.size(); ++k) {
    EXPECT_EQ(a.sensors.rows[k].gyro_rad_s, b.sensors.rows[k].gyro_rad_s);
    if (k < c.sensors.rows.size() && a.sensors.rows[k].gyro_rad_s != c.sensors.rows[k].gyro_rad_s) differs = true;
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace quadnav::sim
