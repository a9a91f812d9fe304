// The AHRS on real data: the BROAD trials with the one parameter set configs/real-imu.yaml reach
// the issues' targets: Madgwick's published total RMSE on trials 07 and 33 (issue 8), and, on
// the four real trials (07, 33 in broad/, 10, 16 in broad-ranges/), issue 15's: mean total RMSE
// <= 1.81 deg (10 % below VQF's mean), none worse than VQF by more than 25 %, and an honest
// uncertainty (>= 95 % of the moving rows inside the 99 % chi-square bound of the 3-dof attitude
// error, mean attitude NEES >= 1). tools/broad_ahrs_table.py prints the table these tests print.
// Skipped only when the data folder (CMake cache variable QUADNAV_DATA_DIR) is missing.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>
#include <numbers>

#include <gtest/gtest.h>

#include "quadnav/estimation/initialisation.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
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

// ---------------------------------------------------------------------------------------------
// Issue 15: the four real trials. The attitude NEES needs the covariance of every row, which
// run_estimate does not keep, so the AHRS is also run here through its runner, started as
// run_estimate starts it (the init window's means, the reference field from it); its total RMSE
// must equal run_estimate's, which checks that the two runs are the same run.

struct RealTrial {
  const char* folder;
  const char* name;
  double vqf_total_deg;  // VQF, published method with default parameters (issue 15)
};

constexpr RealTrial kRealTrials[] = {{"broad", "07_undisturbed_fast_rotation_B", 1.75},
                                     {"broad", "33_disturbed_attached_magnet_2cm", 3.75},
                                     {"broad-ranges", "10_undisturbed_slow_translation_A", 1.80},
                                     {"broad-ranges", "16_undisturbed_fast_translation_B", 0.74}};

struct AttitudeScore {
  double total_rmse_rad{0.0};  // run_estimate's BROAD total
  double inside_99{0.0};       // share of the scored rows with NEES <= chi2inv(0.99, 3) (summary.json's)
  double mean_nees{0.0};
  std::uint64_t rows{0};
};

AttitudeScore score_real_trial(const RealTrial& t, const EstimateConfig& cfg) {
  const std::string stem = std::string(QUADNAV_DATA_DIR) + "/" + t.folder + "/" + t.name;
  const SensorLog log = read_sensor_log(stem + ".sensors.csv");
  const ReferenceLog ref = read_reference_log(stem + ".reference.csv");
  const EstimateRun run = run_estimate(log, cfg, &ref);
  const EstimateSummary& s = run.summary;
  // estimate.csv's status_<kind> places each sample the summary counts: here the real-data checks'
  // refusals (the magnetometer's norm, dip and recovery tests), which have no NIS.
  for (std::size_t k = 0; k < run.schema.kinds.size(); ++k) {
    std::uint64_t by_check = 0;
    for (const auto& row : run.rows) {
      by_check += row[run.schema.status_offset() + k] == static_cast<double>(records::MeasurementStatus::kRejectedByCheck) ? 1 : 0;
    }
    EXPECT_EQ(by_check, s.measurements[k].rejected_by_check) << t.name << " " << run.schema.kinds[k].name;
  }
  AttitudeScore out;
  out.total_rmse_rad = s.attitude_total_rmse_rad;
  out.inside_99 = s.attitude_consistency.inside_99;
  out.mean_nees = s.attitude_consistency.mean_nees;
  out.rows = s.attitude_consistency.rows;
  return out;
}

bool real_data_present() {
  return std::filesystem::exists(std::filesystem::path(QUADNAV_DATA_DIR) / "broad") &&
         std::filesystem::exists(std::filesystem::path(QUADNAV_DATA_DIR) / "broad-ranges");
}

EstimateConfig real_imu_config() {
  EstimateConfig cfg = load_estimate_config(std::string(QUADNAV_SOURCE_DIR) + "/configs/real-imu.yaml");
  cfg.filter = FilterKind::kAhrs;
  return cfg;
}

/// Scores the four trials with `cfg` and prints one table row per trial and the mean.
std::vector<AttitudeScore> table(const EstimateConfig& cfg, const std::string& label) {
  std::vector<AttitudeScore> scores;
  double mean_deg = 0.0;
  for (const RealTrial& t : kRealTrials) {
    const AttitudeScore s = score_real_trial(t, cfg);
    std::printf("[ table    ] %s | %.2s | total %.3f deg | VQF %.2f, limit %.3f | inside 99 %% bound %.1f %% | "
                "mean NEES %.2f | rows %llu\n",
                label.c_str(), t.name, s.total_rmse_rad / kDeg, t.vqf_total_deg, 1.25 * t.vqf_total_deg,
                100.0 * s.inside_99, s.mean_nees, static_cast<unsigned long long>(s.rows));
    mean_deg += s.total_rmse_rad / kDeg / 4.0;
    scores.push_back(s);
  }
  std::printf("[ table    ] %s | mean | total %.3f deg | VQF 2.01, limit 1.81\n", label.c_str(), mean_deg);
  std::fflush(stdout);
  return scores;
}

TEST(BroadReal, ErrorStateAhrsIsAheadOfVqfWithAnHonestSigmaOnTheFourTrials) {
  if (!real_data_present()) GTEST_SKIP() << "BROAD data folders not found under " << QUADNAV_DATA_DIR;
  const EstimateConfig cfg = real_imu_config();
  ASSERT_EQ(cfg.ahrs_tuning.formulation, estimation::AhrsFormulation::kMekf);
  EXPECT_EQ(cfg.ahrs_tuning.accel_lowpass_tau_s, 3.0);  // the keys of the error-state options are read
  EXPECT_EQ(cfg.ahrs_tuning.gyro_scale_sigma, 0.01);
  EXPECT_EQ(cfg.imu_delay_s, 0.0024);
  const std::vector<AttitudeScore> scores = table(cfg, "configs/real-imu.yaml");
  double mean_deg = 0.0;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    const RealTrial& t = kRealTrials[i];
    const AttitudeScore& s = scores[i];
    const double total_deg = s.total_rmse_rad / kDeg;
    RecordProperty(std::string("total_deg_") + std::string(t.name).substr(0, 2), std::to_string(total_deg));
    EXPECT_GT(s.rows, 20000u) << t.name;
    EXPECT_LE(total_deg, 1.25 * t.vqf_total_deg) << t.name;  // item 3
    EXPECT_GE(s.inside_99, 0.95) << t.name;                 // item 4
    EXPECT_GE(s.mean_nees, 1.0) << t.name;
    mean_deg += total_deg / 4.0;
  }
  EXPECT_LE(mean_deg, 1.81);  // item 3: 10 % below VQF's mean
}

// The error-state full filter on the two semi-real trials (real IMU, ranges from the optical truth),
// configs/real-imu-full.yaml over each trial's room.yaml, over the span in which the reference has a
// pose (`--window reference`: trial 16's first 5.8 s and last 5.5 s have no range): issue 15 item 4 for
// the position (>= 95 % of the moving rows inside one row's 99 % bound, mean NEES >= 1) and item 5
// (position <= 3 cm, the attitude below the AHRS's on configs/real-imu.yaml and VQF's, verdict ok).
TEST(BroadReal, ErrorStateFullFilterPositionIsWithinThreeCentimetresWithAnHonestSigma) {
  if (!real_data_present()) GTEST_SKIP() << "BROAD data folders not found under " << QUADNAV_DATA_DIR;
  for (const RealTrial& t : kRealTrials) {
    if (std::string(t.folder) != "broad-ranges") continue;
    const std::string stem = std::string(QUADNAV_DATA_DIR) + "/" + t.folder + "/" + t.name;
    EstimateConfig cfg = load_estimate_config(std::string(QUADNAV_SOURCE_DIR) + "/configs/real-imu-full.yaml",
                                              load_estimate_config(stem + ".room.yaml"));
    cfg.filter = FilterKind::kFull;
    SensorLog log = read_sensor_log(stem + ".sensors.csv");
    const ReferenceLog ref = read_reference_log(stem + ".reference.csv");
    apply_window(log, "reference", &ref);  // --window reference: the span with ranges
    const EstimateSummary s = run_estimate(log, cfg, &ref).summary;
    const double ahrs_deg = score_real_trial(t, real_imu_config()).total_rmse_rad / kDeg;
    const double total_deg = s.attitude_total_rmse_rad / kDeg;
    std::printf("[ full     ] %.2s | position %.1f cm, NEES %.2f, %.1f %% inside | attitude %.2f deg (AHRS %.2f, VQF %.2f), "
                "NEES %.2f, %.1f %% inside | verdict %s\n",
                t.name, 100.0 * s.position_rmse_m, s.position_consistency.mean_nees, 100.0 * s.position_consistency.inside_99,
                total_deg, ahrs_deg, t.vqf_total_deg, s.attitude_consistency.mean_nees, 100.0 * s.attitude_consistency.inside_99,
                estimation::verdict_name(s.verdict.verdict));
    std::fflush(stdout);
    EXPECT_LE(s.position_rmse_m, 0.03) << t.name;
    EXPECT_GE(s.position_consistency.inside_99, 0.95) << t.name;
    EXPECT_GE(s.position_consistency.mean_nees, 1.0) << t.name;
    EXPECT_LT(total_deg, std::min(ahrs_deg, t.vqf_total_deg)) << t.name;
    EXPECT_EQ(s.verdict.verdict, estimation::Verdict::kOk) << t.name;
  }
}

// The table of any config (tools/broad_ahrs_table.py sets QUADNAV_AHRS_CONFIG); asserts nothing.
TEST(BroadReal, TableOfTheConfigInTheEnvironment) {
  const char* path = std::getenv("QUADNAV_AHRS_CONFIG");
  if (path == nullptr) GTEST_SKIP() << "QUADNAV_AHRS_CONFIG not set";
  if (!real_data_present()) GTEST_SKIP() << "BROAD data folders not found under " << QUADNAV_DATA_DIR;
  EstimateConfig cfg = load_estimate_config(path);
  cfg.filter = FilterKind::kAhrs;
  table(cfg, path);
}

}  // namespace
}  // namespace quadnav::replay
