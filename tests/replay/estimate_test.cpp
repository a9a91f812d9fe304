// The offline estimation path on a simulated flight: both filters run over sensors.csv-equivalent
// logs and are scored against the truth.

#include "quadnav/replay/estimate.hpp"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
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


TEST(Estimate, ErrorRowsAndConsistencyAreTheScoredRowsOwn) {
  // errors.csv has one row per scored row; its attitude NEES, the share inside one row's 99 % bound
  // and the mean are those of the filter as the step left it (the observer's own computation from the
  // runner), and the statuses of estimate.csv count what the summary's counters count.
  const Flown f = fly_default(5, 20.0);
  EstimateConfig cfg;
  cfg.init_window_s = 1.0;
  std::vector<double> own;  // NEES of the attitude at each step that has a reference row
  const auto observe = [&](const records::SensorSample* r, const estimation::FilterRunner& runner) {
    if (r == nullptr) return;
    const records::ReferenceRow* ref = f.truth.at(r->time_us);
    if (ref == nullptr || !ref->q_ned_body) return;
    const Eigen::Vector3d e = estimation::vector_from_quaternion(*ref->q_ned_body * runner.attitude().conjugate());
    own.push_back(math::nees(e, runner.attitude_error_covariance()));
  };
  const EstimateRun run = run_estimate(f.log, cfg, &f.truth, observe);
  const EstimateSummary& s = run.summary;
  ASSERT_EQ(run.error_rows.size(), s.scored_rows);
  ASSERT_EQ(own.size(), s.scored_rows);  // the default score_after_s is 0: every step is scored
  ASSERT_EQ(s.attitude_consistency.rows, s.scored_rows);
  ASSERT_EQ(s.position_consistency.rows, s.scored_rows);
  const records::ErrorSchema& es = run.error_schema;
  EXPECT_EQ(es.columns()[es.nees_offset()], "nees_attitude");
  double sum = 0.0;
  std::uint64_t inside = 0;
  for (std::size_t i = 0; i < own.size(); ++i) {
    EXPECT_NEAR(run.error_rows[i][es.nees_offset()], own[i], 1e-12 * (1.0 + own[i])) << i;
    sum += own[i];
    inside += own[i] <= math::chi2_quantile(0.99, 3) ? 1 : 0;
    EXPECT_GE(run.error_rows[i][es.attitude_offset()], run.error_rows[i][es.attitude_offset() + 2]);  // total >= inclination
  }
  EXPECT_NEAR(s.attitude_consistency.mean_nees, sum / static_cast<double>(own.size()), 1e-9);
  EXPECT_DOUBLE_EQ(s.attitude_consistency.inside_99, static_cast<double>(inside) / static_cast<double>(own.size()));
  EXPECT_GT(s.position_consistency.inside_99, 0.5);  // a working filter on its own model's data

  // status_<kind>: 1 accepted, 2 rejected by the gate ... per row, summing to the counters.
  for (std::size_t k = 0; k < run.schema.kinds.size(); ++k) {
    std::uint64_t accepted = 0, gated = 0;
    for (const auto& row : run.rows) {
      const double c = row[run.schema.status_offset() + k];
      accepted += c == static_cast<double>(records::MeasurementStatus::kAccepted) ? 1 : 0;
      gated += c == static_cast<double>(records::MeasurementStatus::kRejectedByGate) ? 1 : 0;
    }
    EXPECT_EQ(accepted, s.measurements[k].accepted) << run.schema.kinds[k].name;
    EXPECT_EQ(gated, s.measurements[k].rejected) << run.schema.kinds[k].name;
  }
}


TEST(Estimate, RangesOutsideThePlausibilityRangeAreRejectedByACheckInTheirStatus) {
  // The stepper's plausibility range refuses a reading before any update: status 3 in its IR
  // column, as many as faults.ir_out_of_range counts.
  const Flown f = fly_default(6, 5.0);
  EstimateConfig cfg;
  cfg.init_window_s = 1.0;
  cfg.faults.ir_max_m = 1.5;  // the default flight's ranges run past it
  const EstimateRun run = run_estimate(f.log, cfg, &f.truth);
  std::uint64_t by_check = 0;
  for (const auto& row : run.rows) {
    for (std::size_t k = 1; k < run.schema.kinds.size(); ++k) {  // the IR kinds
      by_check += row[run.schema.status_offset() + k] == static_cast<double>(records::MeasurementStatus::kRejectedByCheck) ? 1 : 0;
    }
  }
  EXPECT_GT(run.summary.faults.ir_out_of_range, 0u);
  EXPECT_EQ(by_check, run.summary.faults.ir_out_of_range);
}

}  // namespace
}  // namespace quadnav::replay
