// The offline estimation path on a simulated flight: both filters run over sensors.csv-equivalent
// logs and are scored against the truth.

#include "quadnav/replay/estimate.hpp"
#include "quadnav/replay/start.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "quadnav/estimation/so3.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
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

TEST(Estimate, GyroHoldCurrentStepsEachRowOnItsOwnImuSampleInBothFilters) {
  // gyro_hold: previous (the thesis's loop, (6-10)) integrates row k-1's IMU sample into row k;
  // current (a sensor whose sample at t_k is the motion over the step ending at t_k, e.g. BROAD)
  // row k's own. A changed gyro sample at row m therefore moves the estimate at row m with
  // current, and only from row m + 1 on with previous.
  const Flown f = fly_default(5, 4.0);
  std::size_t m = f.log.rows.size() - 40;
  while (!f.log.rows[m].gyro_rad_s) --m;  // an IMU row (the log interleaves the slower sensors' rows)
  SensorLog changed = f.log;
  *changed.rows[m].gyro_rad_s += Eigen::Vector3d(0.2, -0.1, 0.5);
  for (const FilterKind kind : {FilterKind::kFull, FilterKind::kAhrs}) {
    for (const GyroHold hold : {GyroHold::kPrevious, GyroHold::kCurrent}) {
      EstimateConfig cfg;
      cfg.init_window_s = 1.0;
      cfg.filter = kind;
      cfg.gyro_hold = hold;
      const EstimateRun a = run_estimate(f.log, cfg);
      const EstimateRun b = run_estimate(changed, cfg);
      ASSERT_EQ(a.rows.size(), b.rows.size());
      const double t_m = math::to_seconds(f.log.rows[m].time_us);
      std::size_t i = 0;
      while (i < a.rows.size() && a.rows[i][0] != t_m) ++i;
      ASSERT_LT(i + 1, a.rows.size());
      const std::string what = std::string(kind == FilterKind::kFull ? "full" : "ahrs") +
                               (hold == GyroHold::kCurrent ? ", current" : ", previous");
      // Cell by cell, an empty cell (NaN) equal to an empty one.
      const auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
        return std::equal(x.begin(), x.end(), y.begin(), y.end(),
                          [](double p, double q) { return p == q || (std::isnan(p) && std::isnan(q)); });
      };
      for (std::size_t k = 0; k < i; ++k) EXPECT_TRUE(same(a.rows[k], b.rows[k])) << what << ", row " << k;
      EXPECT_EQ(same(a.rows[i], b.rows[i]), hold == GyroHold::kPrevious) << what;
      EXPECT_FALSE(same(a.rows[i + 1], b.rows[i + 1])) << what;
    }
  }
}

// A log of IMU rows every 10 ms whose gyro and accelerometer are linear in time, so that a value
// read between two samples is known exactly.
SensorLog linear_imu_log(std::size_t n) {
  SensorLog log;
  for (std::size_t k = 0; k < n; ++k) {
    records::SensorSample r;
    r.time_us = 10000 * k;
    const double t = math::to_seconds(r.time_us);
    r.gyro_rad_s = Eigen::Vector3d(t, 2.0 * t, -t);
    r.acc_m_s2 = Eigen::Vector3d(0.5 * t, 0.0, -9.81 + t);
    log.rows.push_back(r);
  }
  return log;
}

TEST(ImuDelay, EachRowReadsItsImuDelayLaterBetweenTheTwoSamplesAroundIt) {
  const SensorLog log = linear_imu_log(20);
  const estimation::ImuGuardConfig guard;
  const SensorLog same = with_imu_delay(log, 0.0, &guard);
  for (std::size_t k = 0; k < log.rows.size(); ++k) EXPECT_EQ(*same.rows[k].gyro_rad_s, *log.rows[k].gyro_rad_s);
  const SensorLog d = with_imu_delay(log, 0.0125, &guard);  // 1.25 periods
  ASSERT_EQ(d.rows.size(), log.rows.size());
  for (std::size_t k = 0; k + 2 < log.rows.size(); ++k) {
    const double t = math::to_seconds(log.rows[k].time_us) + 0.0125;
    EXPECT_EQ(d.rows[k].time_us, log.rows[k].time_us);
    ASSERT_TRUE(d.rows[k].gyro_rad_s && d.rows[k].acc_m_s2) << k;
    EXPECT_NEAR((*d.rows[k].gyro_rad_s - Eigen::Vector3d(t, 2.0 * t, -t)).norm(), 0.0, 1e-12) << k;
    EXPECT_NEAR((*d.rows[k].acc_m_s2 - Eigen::Vector3d(0.5 * t, 0.0, -9.81 + t)).norm(), 0.0, 1e-12) << k;
  }
  // The last rows would read past the last sample: they have none (the log's own rows are intact),
  // and are counted: two rows, gyro and accelerometer.
  std::uint64_t unread = 0;
  with_imu_delay(log, 0.0125, &guard, &unread);
  EXPECT_EQ(unread, 4u);
  EXPECT_FALSE(d.rows[18].gyro_rad_s);
  EXPECT_FALSE(d.rows[19].acc_m_s2);
  EXPECT_TRUE(log.rows[19].gyro_rad_s);
  // A negative delay reads earlier samples; the first row has none.
  const SensorLog early = with_imu_delay(log, -0.005);
  EXPECT_FALSE(early.rows[0].gyro_rad_s);
  EXPECT_NEAR((*early.rows[1].gyro_rad_s)(0), 0.005, 1e-12);
}

TEST(ImuDelay, NothingIsInventedAcrossGapsAndAClippedAxisReachesTheGuardAsItIs) {
  SensorLog log = linear_imu_log(20);
  const estimation::ImuGuardConfig guard;
  // A clipped gyro x at row 6: the rows reading between rows 5 and 6, or 6 and 7, keep its x at the
  // limit (with the guard), their other axes are read as usual.
  (*log.rows[6].gyro_rad_s)(0) = guard.gyro_limit_rad_s;
  // A gap: rows 12 ... 14 have no IMU sample (40 ms between rows 11 and 15).
  for (std::size_t k = 12; k <= 14; ++k) {
    log.rows[k].gyro_rad_s.reset();
    log.rows[k].acc_m_s2.reset();
  }
  const SensorLog d = with_imu_delay(log, 0.004, &guard);  // 0.4 periods
  for (const std::size_t k : {5u, 6u}) {
    const double t = math::to_seconds(log.rows[k].time_us) + 0.004;
    EXPECT_EQ((*d.rows[k].gyro_rad_s)(0), guard.gyro_limit_rad_s) << k;
    EXPECT_NEAR((*d.rows[k].gyro_rad_s)(1), 2.0 * t, 1e-12) << k;
  }
  EXPECT_NEAR((*d.rows[7].gyro_rad_s)(0), 0.074, 1e-12);
  // Without a guard (the AHRS, which has none) the clipped value is read like any other.
  const SensorLog plain = with_imu_delay(log, 0.004);
  EXPECT_NEAR((*plain.rows[5].gyro_rad_s)(0), 0.6 * 0.05 + 0.4 * guard.gyro_limit_rad_s, 1e-12);
  // Row 11 reads at 114 ms, 4 ms after its sample and 36 ms before the next: the nearer is within
  // half a period, so it is taken as is; a row reading in the middle of the gap would get none.
  EXPECT_EQ(*d.rows[11].gyro_rad_s, *log.rows[11].gyro_rad_s);
  EXPECT_FALSE(d.rows[12].gyro_rad_s);
  const SensorLog mid = with_imu_delay(log, 0.016, &guard);  // row 11 reads at 126 ms: in the gap
  EXPECT_FALSE(mid.rows[11].gyro_rad_s);
  EXPECT_FALSE(mid.rows[10].gyro_rad_s);  // 116 ms: 6 ms after row 11's sample, more than half a period
  EXPECT_NEAR((*mid.rows[9].gyro_rad_s)(0), 0.106, 1e-12);  // between rows 10 and 11: read as usual
}

TEST(ImuDelay, AFilterSteppedSampleBySampleRefusesIt) {
  // start_run (the Python Filter's start) cannot read ahead; run_estimate passes the delayed log.
  EstimateConfig cfg;
  cfg.imu_delay_s = 0.002;
  EXPECT_THROW(start_run(linear_imu_log(20), cfg), io::InputError);
}

}  // namespace
}  // namespace quadnav::replay
