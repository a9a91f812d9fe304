// Never silently wrong (issue 14): the cases that ran to exit 0 with a wrong estimate and no word,
// each on the default flight (sim::fly_in_memory + replay::run_estimate with the default, robust
// profile). Each ends in a bounded error or a flagged, named verdict; the thesis profile keeps the
// thesis's filter (no protection) but still says when its estimate cannot be trusted.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/estimation/ahrs_model.hpp"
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

// The magnetometer's fusion timeout (issue 14 item 4): a heading lockout made on purpose. The
// default flight's log with the field of its init window turned about the vertical, so that the
// filter starts with a heading wrong by kWrongDeg: every reading after it disagrees with the
// estimate and the gate rejects it. With the timeout at infinity the heading stays locked out;
// with the robust default the yaw is reset to the magnetometer's heading once the readings have
// been rejected for mag_fusion_timeout_s.

constexpr double kWrongDeg = 120.0;
constexpr double kRecoveredDeg = 10.0;  // a heading within this of the truth has recovered

// The log with the field of the init window turned by kWrongDeg about the body's z axis (the
// vehicle sits level there): the filter starts with its heading that far off.
records::SensorLog wrong_initial_heading(double window_s) {
  records::SensorLog log = default_flight().sensors;
  const std::uint64_t end_us = log.rows.front().time_us + math::duration_us(window_s);
  const double a = math::deg_to_rad(kWrongDeg);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (records::SensorSample& r : log.rows) {
    if (r.time_us > end_us) break;
    if (r.mag) r.mag = turn * *r.mag;
  }
  return log;
}

struct Lockout {
  replay::EstimateRun run;
  double start_s{0.0};      // the first row's time
  double recovered_s{std::numeric_limits<double>::quiet_NaN()};  // from the start; NaN: never
  double end_error_deg{0.0};
};

// The yaw error over the run: recovered from the first row after which it stays within
// kRecoveredDeg to the end.
Lockout run(replay::FilterKind filter, estimation::FilterEngine engine, double timeout_s) {
  replay::EstimateConfig c = replay::estimate_config_for(estimation::Profile::kRobust);
  c.filter = filter;
  c.full_tuning.engine = engine;
  c.faults.mag_fusion_timeout_s = timeout_s;
  Lockout l;
  l.run = replay::run_estimate(wrong_initial_heading(c.init_window_s), c, &default_flight().truth);
  const int psi = filter == replay::FilterKind::kFull ? int{estimation::kNavPsi} : int{estimation::kAhrsPsi};
  l.start_s = l.run.rows.front()[0];
  bool recovered = false;
  for (const auto& row : l.run.rows) {
    const records::ReferenceRow* ref = default_flight().truth.at(math::to_microseconds(row[0]));
    if (ref == nullptr || !ref->euler_rad) continue;
    const double err = std::abs(math::rad_to_deg(math::wrap_pi(row[1 + psi] - (*ref->euler_rad)(2))));
    l.end_error_deg = err;
    if (err > kRecoveredDeg) {
      recovered = false;
    } else if (!recovered) {
      recovered = true;
      l.recovered_s = row[0] - l.start_s;
    }
  }
  if (!recovered) l.recovered_s = std::numeric_limits<double>::quiet_NaN();
  return l;
}

struct Case {
  const char* name;
  replay::FilterKind filter;
  estimation::FilterEngine engine;
};

class HeadingLockout : public ::testing::TestWithParam<Case> {};

TEST_P(HeadingLockout, StaysLockedOutWithoutTheTimeoutAndRecoversWithIt) {
  const Case& k = GetParam();
  const double timeout = estimation::profile_faults(estimation::Profile::kRobust).mag_fusion_timeout_s;
  const Lockout off = run(k.filter, k.engine, std::numeric_limits<double>::infinity());
  const Lockout on = run(k.filter, k.engine, timeout);
  std::printf("%s: timeout off: recovered at %.2f s, end error %.1f deg, resets %llu; timeout %.3g s: recovered at %.2f s, "
              "end error %.1f deg, resets %llu\n",
              k.name, off.recovered_s, off.end_error_deg,
              static_cast<unsigned long long>(off.run.summary.faults.mag_fusion_timeout_resets), timeout, on.recovered_s,
              on.end_error_deg, static_cast<unsigned long long>(on.run.summary.faults.mag_fusion_timeout_resets));
  // Without the timeout: still locked out well after it would have fired (the full filter to the
  // end of the flight, measured ~90 deg off; the AHRS until its yaw sigma has grown enough for the
  // gate to pass a reading, measured at 21 s).
  EXPECT_EQ(off.run.summary.faults.mag_fusion_timeout_resets, 0u);
  EXPECT_FALSE(off.recovered_s <= timeout + 5.0) << "recovered at " << off.recovered_s << " s";
  if (k.filter == replay::FilterKind::kFull) {
    EXPECT_GT(off.end_error_deg, 45.0);
  }
  // With it: one reset, within the timeout + 1 s (measured 5.01 s), to the end of the flight.
  EXPECT_EQ(on.run.summary.faults.mag_fusion_timeout_resets, 1u);
  EXPECT_LE(on.recovered_s, timeout + 1.0);
  EXPECT_GT(on.recovered_s, timeout);  // not before the timeout: the gate is given its chance
  EXPECT_LT(on.end_error_deg, kRecoveredDeg);
  const auto& events = on.run.summary.verdict.events;
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) { return e.what == "mag_fusion_timeout_reset"; }));
  EXPECT_NE(on.run.summary.verdict.verdict, estimation::Verdict::kOk);
  // summary.json counts it, either filter.
  EXPECT_NE(on.run.summary.json().str().find("\"mag_fusion_timeout_resets\": 1"), std::string::npos);
}

TEST(HeadingLockout, TheThesisProfileHasNoTimeout) {
  EXPECT_FALSE(std::isfinite(estimation::profile_faults(estimation::Profile::kThesis).mag_fusion_timeout_s));
  replay::EstimateConfig c = replay::estimate_config_for(estimation::Profile::kThesis);
  c.filter = replay::FilterKind::kFull;
  const replay::EstimateRun r = replay::run_estimate(wrong_initial_heading(c.init_window_s), c, &default_flight().truth);
  EXPECT_EQ(r.summary.faults.mag_fusion_timeout_resets, 0u);
}

INSTANTIATE_TEST_SUITE_P(Filters, HeadingLockout,
                         ::testing::Values(Case{"full_ekf", replay::FilterKind::kFull, estimation::FilterEngine::kEkf},
                                           Case{"full_ukf", replay::FilterKind::kFull, estimation::FilterEngine::kUkf},
                                           Case{"ahrs", replay::FilterKind::kAhrs, estimation::FilterEngine::kEkf}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace quadnav
