// The offline estimation path on a simulated flight: both filters run over sensors.csv-equivalent
// logs and are scored against the truth.

#include "quadnav/replay/estimate.hpp"

#include <filesystem>

#include <gtest/gtest.h>

#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::replay {
using records::SensorLog;
using records::ReferenceLog;
using records::read_sensor_log;
using records::read_reference_log;
namespace {

struct Flown {
  SensorLog log;
  ReferenceLog truth;
};

Flown fly_default(std::uint64_t seed, double duration_s) {
  sim::Scenario s = sim::default_scenario();
  s.seed = seed;
  s.duration_s = duration_s;
  const auto dir = std::filesystem::temp_directory_path() / ("quadnav_replay_" + std::to_string(seed));
  std::filesystem::create_directories(dir);
  sim::fly(s, dir.string());
  Flown f{read_sensor_log((dir / "sensors.csv").string()), read_reference_log((dir / "truth.csv").string())};
  std::filesystem::remove_all(dir);
  return f;
}

TEST(Estimate, FullFilterBeatsTheAhrsOnAttitudeOnTheSameFlight) {
  // The thesis's finding (6-4-3): the AHRS's static accelerometer model mistakes the specific
  // force of the manoeuvres and the accelerometer bias for tilt; the full filter estimates both.
  const Flown f = fly_default(7, 60.0);
  EstimateConfig full;
  full.init_window_s = 1.0;
  EstimateConfig ahrs = full;
  ahrs.filter = FilterKind::kAhrs;
  const EstimateRun rf = run_estimate(f.log, full, &f.truth);
  const EstimateRun ra = run_estimate(f.log, ahrs, &f.truth);
  const double inc_full = rf.summary.attitude_inclination_rmse_rad;
  const double inc_ahrs = ra.summary.attitude_inclination_rmse_rad;
  RecordProperty("inclination_rmse_full_deg", std::to_string(inc_full * 57.29578));
  RecordProperty("inclination_rmse_ahrs_deg", std::to_string(inc_ahrs * 57.29578));
  EXPECT_LT(inc_full, inc_ahrs);
  EXPECT_LT(rf.summary.position_rmse_m, 0.06);
  EXPECT_EQ(rf.summary.measurements.size(), 7u);
  EXPECT_GT(rf.summary.measurements[1].accepted, 1000u);  // X1 ranges were used
}

TEST(Estimate, SameInputSameEstimate) {
  const Flown f = fly_default(3, 5.0);
  const EstimateRun a = run_estimate(f.log, EstimateConfig{}, &f.truth);
  const EstimateRun b = run_estimate(f.log, EstimateConfig{}, &f.truth);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    for (std::size_t j = 0; j < a.rows[i].size(); ++j) {
      const double x = a.rows[i][j], y = b.rows[i][j];
      EXPECT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << i << "," << j;
    }
  }
}

}  // namespace
}  // namespace quadnav::replay
