// The AHRS on real data: both BROAD trials with the one parameter set configs/real-imu.yaml reach
// the targets (Madgwick's published total RMSE, 5.0 deg on trial 07 and 7.1 deg on 33).
// Skipped only when the data folder (CMake cache variable QUADNAV_DATA_DIR) is missing.

#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "quadnav/replay/estimate.hpp"

namespace quadnav::replay {
using records::SensorLog;
using records::ReferenceLog;
using records::read_sensor_log;
using records::read_reference_log;
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Trial {
  const char* name;
  double target_total_deg;
};
// gtest prints the case by its name (not as raw bytes) in failure messages.
void PrintTo(const Trial& c, std::ostream* os) { *os << c.name; }

EstimateSummary run_trial(const std::string& name) {
  const std::string dir = std::string(QUADNAV_DATA_DIR) + "/broad/";
  const SensorLog log = read_sensor_log(dir + name + ".sensors.csv");
  const ReferenceLog ref = read_reference_log(dir + name + ".reference.csv");
  EstimateConfig cfg = load_estimate_config(std::string(QUADNAV_SOURCE_DIR) + "/configs/real-imu.yaml");
  cfg.filter = FilterKind::kAhrs;
  return run_estimate(log, cfg, &ref).summary;
}

class Broad : public ::testing::TestWithParam<Trial> {};

TEST_P(Broad, RealImuConfigReachesTheTarget) {
  const std::filesystem::path dir = std::filesystem::path(QUADNAV_DATA_DIR) / "broad";
  if (!std::filesystem::exists(dir)) {
    GTEST_SKIP() << "BROAD data folder " << dir << " not found; set -DQUADNAV_DATA_DIR=<folder with broad/>";
  }
  const Trial t = GetParam();
  const EstimateSummary s = run_trial(t.name);
  RecordProperty("total_deg", std::to_string(s.attitude_total_rmse_rad / kDeg));
  RecordProperty("heading_deg", std::to_string(s.attitude_heading_rmse_rad / kDeg));
  RecordProperty("inclination_deg", std::to_string(s.attitude_inclination_rmse_rad / kDeg));
  EXPECT_GT(s.scored_rows, 20000u);  // the moving rows of the trial were scored
  EXPECT_LE(s.attitude_total_rmse_rad, t.target_total_deg * kDeg);
  ASSERT_EQ(s.measurements.size(), 3u);  // acc, mag, rest
  EXPECT_EQ(s.measurements[1].name, "mag");
  EXPECT_GT(s.measurements[2].accepted, 1000u);  // rest was detected in the still phases
}

INSTANTIATE_TEST_SUITE_P(Trials, Broad,
                         ::testing::Values(Trial{"07_undisturbed_fast_rotation_B", 5.0},
                                           Trial{"33_disturbed_attached_magnet_2cm", 7.1}),
                         [](const ::testing::TestParamInfo<Trial>& i) { return std::string("Trial") + std::string(i.param.name).substr(0, 2); });

TEST(Broad, MagnetTrialRejectsTheDisturbedFieldAndUndisturbedTrialKeepsMostOfIt) {
  const std::filesystem::path dir = std::filesystem::path(QUADNAV_DATA_DIR) / "broad";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "BROAD data folder " << dir << " not found";
  const EstimateSummary s33 = run_trial("33_disturbed_attached_magnet_2cm");
  const EstimateSummary s07 = run_trial("07_undisturbed_fast_rotation_B");
  const auto& m33 = s33.measurements[1];
  const auto& m07 = s07.measurements[1];
  const double total33 = static_cast<double>(m33.accepted + m33.rejected + m33.invalid + m33.rejected_by_check);
  const double total07 = static_cast<double>(m07.accepted + m07.rejected + m07.invalid + m07.rejected_by_check);
  // The magnet is attached for ~90 s of 169 s.
  EXPECT_GT(static_cast<double>(m33.rejected_by_check) / total33, 0.25);
  EXPECT_LT(static_cast<double>(m07.rejected_by_check) / total07, 0.35);
  // Heading-only: the disturbance cannot reach the inclination.
  EXPECT_LT(s33.attitude_inclination_rmse_rad, 2.0 * kDeg);
}

}  // namespace
}  // namespace quadnav::replay
