// Never silently wrong (issue 14): the cases that ran to exit 0 with a wrong estimate and no word,
// each on the default flight (sim::fly_in_memory + replay::run_estimate with the default, robust
// profile). Each ends in a bounded error or a flagged, named verdict; the thesis profile keeps the
// thesis's filter (no protection) but still says when its estimate cannot be trusted.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav {
namespace {

using estimation::Verdict;

const sim::FlightLog& default_flight() {
  static const sim::FlightLog log = [] {
    sim::Scenario s = sim::default_scenario();
    s.seed = 7;
    return sim::fly_in_memory(s);
  }();
  return log;
}

replay::EstimateRun run(const records::SensorLog& log, estimation::IrMask ir = estimation::kAllIr,
                        estimation::Profile p = estimation::Profile::kRobust) {
  replay::EstimateConfig c = replay::estimate_config_for(p);
  c.filter = replay::FilterKind::kFull;
  c.ir = ir;
  return replay::run_estimate(log, c, &default_flight().truth);
}

// Largest position error over the rows flagged valid (and that error over 4 sigma + 5 cm, the
// most a consistent valid row may be off), and over all rows.
struct RowErrors {
  double valid_max_m{0.0};
  double valid_max_over_sigma{0.0};
  double all_max_m{0.0};
  std::size_t invalid_rows{0};
};
RowErrors row_errors(const replay::EstimateRun& r) {
  RowErrors e;
  const std::size_t pv = r.schema.validity_offset();  // position_valid
  for (const auto& row : r.rows) {
    const records::ReferenceRow* ref = default_flight().truth.at(math::to_microseconds(row[0]));
    if (ref == nullptr) continue;
    const Eigen::Vector3d p(row[1 + estimation::kNavX], row[2 + estimation::kNavX], row[3 + estimation::kNavX]);
    const double err = (p - *ref->position_ned_m).norm();
    e.all_max_m = std::max(e.all_max_m, err);
    if (row[pv] == 1.0) {
      e.valid_max_m = std::max(e.valid_max_m, err);
      const std::size_t so = r.schema.sigma_offset() + estimation::kNavX;
      const double sigma = std::max({row[so], row[so + 1], row[so + 2]});
      e.valid_max_over_sigma = std::max(e.valid_max_over_sigma, err / (4.0 * sigma + 0.05));
    } else {
      ++e.invalid_rows;
    }
  }
  return e;
}

TEST(NeverSilentlyWrong, TheDefaultFlightIsOkInBothProfiles) {
  for (const auto p : {estimation::Profile::kRobust, estimation::Profile::kThesis}) {
    const replay::EstimateRun r = run(default_flight().sensors, estimation::kAllIr, p);
    EXPECT_EQ(r.summary.verdict.verdict, Verdict::kOk) << r.summary.verdict.line();
    EXPECT_LT(r.summary.position_rmse_m, 0.05);
    EXPECT_EQ(row_errors(r).invalid_rows, 0u);
  }
}

TEST(NeverSilentlyWrong, AnUnobservableSetIsInvalidNotThousandsOfMetres) {
  // X1 and Z1 only: y is never measured. Today's main: ~2000 m RMSE, NEES 1e7, exit 0.
  const estimation::IrMask x1z1 = estimation::parse_ir_mask("X1,Z1");
  const replay::EstimateRun r = run(default_flight().sensors, x1z1);
  EXPECT_EQ(r.summary.verdict.verdict, Verdict::kInvalid) << r.summary.verdict.line();
  const RowErrors e = row_errors(r);
  EXPECT_GT(e.invalid_rows, r.rows.size() / 2);
  // y is never measured: invalid from the start, nowhere silently wrong.
  EXPECT_EQ(e.valid_max_m, 0.0);
  // The thesis profile has no supervisor, so the error runs away, but the verdict says so.
  const replay::EstimateRun t = run(default_flight().sensors, x1z1, estimation::Profile::kThesis);
  EXPECT_EQ(t.summary.verdict.verdict, Verdict::kInvalid) << t.summary.verdict.line();
}

TEST(NeverSilentlyWrong, GyroSamplesBeyondThePhysicalLimitAreRejected) {
  // Six gyro samples of 1e6 rad/s: today 4.6e43 m with gyro_clipped: 6 as the only word.
  records::SensorLog log = default_flight().sensors;
  int n = 0;
  for (auto& row : log.rows) {
    if (row.gyro_rad_s && math::to_seconds(row.time_us) > 20.0 && n < 6) {
      (*row.gyro_rad_s)(n % 3) = 1e6;
      ++n;
    }
  }
  ASSERT_EQ(n, 6);
  const replay::EstimateRun r = run(log);
  EXPECT_EQ(r.summary.faults.imu.beyond_limit_imu, 6u);
  EXPECT_LT(r.summary.position_rmse_m, 0.06);
  EXPECT_EQ(r.summary.verdict.verdict, Verdict::kDegraded) << r.summary.verdict.line();
  EXPECT_NE(r.summary.verdict.line().find("imu_samples_rejected"), std::string::npos) << r.summary.verdict.line();
}

TEST(NeverSilentlyWrong, AForwardTimeJumpEndsDeadReckoningInsteadOfIntegratingAcrossIt) {
  // A jump of 100 s in the log's times from t = 30 s: today up to 1.5e6 m.
  records::SensorLog log = default_flight().sensors;
  const std::uint64_t jump = 100 * 1'000'000ULL;
  for (auto& row : log.rows) {
    if (row.time_us > 30'000'000ULL) row.time_us += jump;
  }
  replay::EstimateConfig c = replay::estimate_config_for(estimation::Profile::kRobust);
  c.filter = replay::FilterKind::kFull;
  const replay::EstimateRun r = replay::run_estimate(log, c, nullptr);
  EXPECT_EQ(r.summary.faults.dead_reckoning_ends, 1u);
  EXPECT_EQ(r.summary.verdict.verdict, Verdict::kDegraded) << r.summary.verdict.line();
  // Every row after the jump: the filter re-initialised from the measurements, inside the room.
  double worst_outside = 0.0;
  for (const auto& row : r.rows) {
    if (row[0] < 130.0) continue;
    const Eigen::Vector3d p(row[1 + estimation::kNavX], row[2 + estimation::kNavX], row[3 + estimation::kNavX]);
    worst_outside = std::max({worst_outside, -p(0), p(0) - 4.0, -p(1), p(1) - 4.0, p(2), -4.0 - p(2)});
  }
  EXPECT_LT(worst_outside, 0.3);
}

TEST(NeverSilentlyWrong, AllIrDeadIsFlaggedAndTheGatesDoNotLockTheRangesOut) {
  // All six IR sensors give nothing for 4 s from t = 20 s, then come back. Today's main: the gates
  // reject the good readings after the dropout (1.4 m error a second later, 0.16 m with gates off).
  records::SensorLog log = default_flight().sensors;
  for (auto& row : log.rows) {
    const double t = math::to_seconds(row.time_us);
    if (t >= 20.0 && t < 24.0) row.ir_m.fill(std::nullopt);
  }
  const replay::EstimateRun r = run(log);
  const RowErrors e = row_errors(r);
  EXPECT_GT(e.invalid_rows, 0u) << "the dead reckoning limit (2 s) must flag the position";
  // A second after the ranges are back the estimate is good again (no lockout).
  double after_max = 0.0;
  for (const auto& row : r.rows) {
    if (row[0] < 25.0 || row[0] > 26.0) continue;
    const records::ReferenceRow* ref = default_flight().truth.at(math::to_microseconds(row[0]));
    if (ref == nullptr) continue;
    const Eigen::Vector3d p(row[1 + estimation::kNavX], row[2 + estimation::kNavX], row[3 + estimation::kNavX]);
    after_max = std::max(after_max, (p - *ref->position_ned_m).norm());
  }
  EXPECT_LT(after_max, 0.3);
  // Flagged rows are where the big errors were; a valid row is within its sigma.
  EXPECT_LT(e.valid_max_over_sigma, 1.0) << "valid max " << e.valid_max_m << " m";
  EXPECT_NE(r.summary.verdict.verdict, Verdict::kOk);
}

}  // namespace
}  // namespace quadnav
