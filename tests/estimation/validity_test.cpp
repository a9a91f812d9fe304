// The validity rules (estimation/validity.hpp) and the verdict of a run, each rule on its own.

#include "quadnav/estimation/validity.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace quadnav::estimation {
namespace {

// "no value" for a row's RMSE or NEES (the NAN macro is a float: -Wdouble-promotion)
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

constexpr std::uint64_t kSecond = 1'000'000;

GroupView good_view() {
  GroupView v;
  v.position_ned_m = Eigen::Vector3d(2.0, 2.0, -1.0);
  v.position_sigma_m = Eigen::Vector3d::Constant(0.05);
  v.velocity_sigma_m_s = Eigen::Vector3d::Constant(0.05);
  v.attitude_sigma_rad = Eigen::Vector3d::Constant(0.01);
  return v;
}

TEST(Validity, ValidWhileRangesArriveAndSigmasAreSmall) {
  ValidityMonitor m({}, math::Room{});
  m.start(0, {true, true, true});
  for (std::uint64_t t = 0; t <= 10 * kSecond; t += kSecond / 10) {
    m.range_accepted(t, 0);
    m.range_accepted(t, 1);
    m.range_accepted(t, 2);
    const Validity v = m.update(t, good_view());
    ASSERT_TRUE(v.position && v.velocity && v.attitude) << t;
  }
  EXPECT_TRUE(m.events().empty());
  EXPECT_EQ(m.invalid_s()[0], 0.0);
}

TEST(Validity, DeadReckoningLimitEndsPositionAndVelocity) {
  ValidityConfig c;
  c.dead_reckoning_limit_s = 2.0;
  ValidityMonitor m(c, math::Room{});
  m.start(0, {true, true, true});
  EXPECT_TRUE(m.update(2 * kSecond, good_view()).position);  // exactly at the limit: still valid
  const Validity v = m.update(2 * kSecond + 1, good_view());
  EXPECT_FALSE(v.position);
  EXPECT_FALSE(v.velocity);
  // No axis ranged for as long: the full filter's tilt rests on the gyro and the magnetometer.
  EXPECT_FALSE(v.attitude);
  ASSERT_EQ(m.events().size(), 3u);
  EXPECT_EQ(m.events()[0].what, "position_invalid");
  EXPECT_NE(m.events()[0].why.find("no accepted IR range"), std::string::npos) << m.events()[0].why;
  EXPECT_EQ(m.events()[2].what, "attitude_invalid");
  EXPECT_NE(m.events()[2].why.find("on any axis"), std::string::npos) << m.events()[2].why;
  // A range brings all three back, and says so.
  for (int axis = 0; axis < 3; ++axis) m.range_accepted(3 * kSecond, axis);
  EXPECT_TRUE(m.update(3 * kSecond, good_view()).position);
  EXPECT_EQ(m.events().back().what, "attitude_valid");
  EXPECT_NEAR(m.invalid_s()[0], 1.0, 1e-5);
}

TEST(Validity, OneRangedAxisKeepsTheAttitude) {
  ValidityMonitor m({}, math::Room{});
  m.start(0, {true, true, true});
  for (std::uint64_t t = 0; t <= 3 * kSecond; t += kSecond / 10) m.range_accepted(t, 2);  // z only
  const Validity v = m.update(3 * kSecond, good_view());
  EXPECT_FALSE(v.position);  // x and y dead-reckoned past the limit
  EXPECT_TRUE(v.attitude);
  // Without a position (the AHRS) the rule does not apply.
  ValidityMonitor a({}, math::Room{});
  GroupView attitude_only;
  attitude_only.attitude_sigma_rad = Eigen::Vector3d::Constant(0.01);
  EXPECT_TRUE(a.update(10 * kSecond, attitude_only).attitude);
}

TEST(Validity, MagnetometerRejectedForTheStreakFlagsTheAttitudeUntilAcceptedAsLong) {
  ValidityConfig c;
  ValidityMonitor m(c, math::Room{});
  m.start(0, {true, true, true});
  const auto streak = static_cast<std::uint64_t>(c.rejection_streak_s * 1e6);
  const std::uint64_t step = kSecond / 100;
  // One step at `at`: every axis ranged, the magnetometer's reading accepted or rejected; the
  // attitude's validity.
  const auto attitude_at = [&m](std::uint64_t at, bool mag_accepted) {
    for (int axis = 0; axis < 3; ++axis) m.range_accepted(at, axis);
    if (mag_accepted) {
      m.mag_accepted(at);
    } else {
      m.mag_rejected(at);
    }
    return m.update(at, good_view()).attitude;
  };
  // Rejected, but not yet for the streak: valid.
  std::uint64_t t = 0;
  for (; t <= streak; t += step) ASSERT_TRUE(attitude_at(t, false)) << t;
  EXPECT_FALSE(attitude_at(t, false));
  EXPECT_NE(m.events().back().why.find("magnetometer"), std::string::npos) << m.events().back().why;
  EXPECT_TRUE(m.last().position);  // the ranges still agree: only the attitude is in doubt
  // A few readings that pass do not clear it (a rotation about the field's axis is not seen) ...
  const std::uint64_t back = t + step;
  for (t = back; t < back + streak / 2; t += step) ASSERT_FALSE(attitude_at(t, true)) << t;
  EXPECT_FALSE(attitude_at(t, false));
  // ... readings accepted for the streak do.
  const std::uint64_t again = t + step;
  for (t = again; t <= again + streak; t += step) ASSERT_FALSE(attitude_at(t, true)) << t;
  EXPECT_TRUE(attitude_at(t, true));
  EXPECT_EQ(m.events().back().what, "attitude_valid");
  // A re-initialisation starts afresh.
  m.mag_rejected(t + step);
  m.start(t + 2 * streak, {true, true, true});
  EXPECT_TRUE(m.update(t + 2 * streak, good_view()).attitude);
}

TEST(Validity, AnAxisWithoutRangesOrWithOnlyRejectedOnesIsInvalid) {
  ValidityConfig c;
  ValidityMonitor m(c, math::Room{});
  m.start(0, {true, false, true});  // y never measured (e.g. X1, Z1 only): invalid from the start
  m.range_accepted(0, 0);
  EXPECT_FALSE(m.update(0, good_view()).position);
  m.range_accepted(3 * kSecond, 0);
  m.range_accepted(3 * kSecond, 2);
  EXPECT_FALSE(m.update(3 * kSecond, good_view()).position);
  EXPECT_NE(m.events().front().why.find("on y"), std::string::npos) << m.events().front().why;

  ValidityMonitor g(c, math::Room{});
  g.start(0, {true, true, true});
  std::uint64_t t = 0;
  for (; t <= kSecond; t += kSecond / 20) {
    g.range_accepted(t, 0);
    g.range_accepted(t, 2);
    g.range_rejected(t, 1);  // the gate keeps rejecting y
    if (t > static_cast<std::uint64_t>(c.rejection_streak_s * 1e6) + kSecond / 20) break;
  }
  EXPECT_FALSE(g.update(t, good_view()).position);
  // One sensor of an axis rejected while the other is accepted: not a streak.
  ValidityMonitor h(c, math::Room{});
  h.start(0, {true, true, true});
  for (t = 0; t <= kSecond; t += kSecond / 20) {
    for (int axis = 0; axis < 3; ++axis) h.range_accepted(t, axis);
    h.range_rejected(t, 1);
  }
  EXPECT_TRUE(h.update(kSecond, good_view()).position);
}

TEST(Validity, NoRangeAtTheStartIsInvalidAtOnce) {
  ValidityMonitor m({}, math::Room{});
  m.start(0, {false, false, false});
  EXPECT_FALSE(m.update(0, good_view()).position);
}

TEST(Validity, SigmaBoundsAndTheRoom) {
  ValidityConfig c;
  ValidityMonitor m(c, math::Room{});
  m.start(0, {true, true, true});
  GroupView v = good_view();
  v.position_sigma_m = Eigen::Vector3d(0.05, c.max_position_sigma_m * 1.01, 0.05);
  EXPECT_FALSE(m.update(1, v).position);
  v = good_view();
  v.position_ned_m = Eigen::Vector3d(2.0, 4.0 + c.room_margin_m + 0.01, -1.0);  // beyond the east wall
  EXPECT_FALSE(m.update(2, v).position);
  v.position_ned_m = Eigen::Vector3d(2.0, 4.0 + c.room_margin_m - 0.01, -1.0);  // inside the margin
  EXPECT_TRUE(m.update(3, v).position);
  v = good_view();
  v.attitude_sigma_rad = Eigen::Vector3d(0.0, 0.0, c.max_attitude_sigma_rad * 1.01);
  EXPECT_FALSE(m.update(4, v).attitude);
  v = good_view();
  v.velocity_sigma_m_s = Eigen::Vector3d::Constant(c.max_velocity_sigma_m_s * 2.0);
  const Validity out = m.update(5, v);
  EXPECT_FALSE(out.velocity);
  EXPECT_TRUE(out.position);
}

TEST(Validity, EndOfDeadReckoningAndANonFiniteStateInvalidateEverything) {
  ValidityMonitor m({}, math::Room{});
  m.start(0, {true, true, true});
  m.end_dead_reckoning(kSecond, "IMU gap");
  Validity v = m.update(kSecond, good_view());
  EXPECT_FALSE(v.position || v.velocity || v.attitude);
  m.start(2 * kSecond, {true, true, true});  // re-initialised from measurements
  v = m.update(2 * kSecond, good_view());
  EXPECT_TRUE(v.position && v.velocity && v.attitude);
  GroupView bad = good_view();
  bad.finite = false;
  v = m.update(3 * kSecond, bad);
  EXPECT_FALSE(v.position || v.velocity || v.attitude);
}

VerdictBuilder builder() { return VerdictBuilder({}, {"position", "attitude"}, {"ir"}, {1}); }

TEST(Verdict, AllValidConsistentRowsAreOk) {
  VerdictBuilder b = builder();
  for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) b.add_row(t, {true, true}, 3.0, 3, {1.0});
  const auto r = b.finish();
  EXPECT_EQ(r.verdict, Verdict::kOk);
  EXPECT_TRUE(r.reasons.empty());
  EXPECT_EQ(r.line(), "verdict: ok");
}

TEST(Verdict, AGroupInvalidForAWhileDegradesAtTheEndInvalidates) {
  {
    VerdictBuilder b = builder();
    for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) {
      b.add_row(t, {!(t > 5 * kSecond && t < 7 * kSecond), true}, kNan, 0, {kNan});
    }
    const auto r = b.finish();
    EXPECT_EQ(r.verdict, Verdict::kDegraded);
    ASSERT_FALSE(r.reasons.empty());
    EXPECT_NE(r.reasons[0].find("position invalid for"), std::string::npos) << r.reasons[0];
  }
  {
    VerdictBuilder b = builder();
    for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) b.add_row(t, {t < 19 * kSecond, true}, kNan, 0, {kNan});
    EXPECT_EQ(b.finish().verdict, Verdict::kInvalid);
  }
  {
    VerdictBuilder b = builder();  // invalid for 15 s of 20, valid again at the end
    for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) {
      b.add_row(t, {!(t > 2 * kSecond && t < 17 * kSecond), true}, kNan, 0, {kNan});
    }
    EXPECT_EQ(b.finish().verdict, Verdict::kInvalid);
  }
}

TEST(Verdict, NeesBeyondItsBoundLongerThanTheWindowDegrades) {
  VerdictConfig c;
  VerdictBuilder b(c, {"attitude"}, {}, {});
  for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) {
    const bool burst = t > 5 * kSecond && t < 5 * kSecond + static_cast<std::uint64_t>((c.window_s + 0.5) * 1e6);
    b.add_row(t, {true}, burst ? 100.0 : 3.0, 3, {});
  }
  const auto r = b.finish();
  EXPECT_EQ(r.verdict, Verdict::kDegraded);
  // A burst shorter than the window is not reported.
  VerdictBuilder s(c, {"attitude"}, {}, {});
  for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 100) {
    const bool burst = t > 5 * kSecond && t < 6 * kSecond;
    s.add_row(t, {true}, burst ? 100.0 : 3.0, 3, {});
  }
  EXPECT_EQ(s.finish().verdict, Verdict::kOk);
}

TEST(Verdict, NisAboveItsBoundForMostOfTheRunInvalidates) {
  VerdictBuilder b = builder();
  for (std::uint64_t t = 0; t <= 20 * kSecond; t += kSecond / 50) b.add_row(t, {true, true}, kNan, 0, {25.0});
  const auto r = b.finish();
  EXPECT_EQ(r.verdict, Verdict::kInvalid);
  EXPECT_NE(r.line().find("NIS ir"), std::string::npos) << r.line();
}

TEST(Verdict, EventsOfTheFaultHandlingDegradeAndAreListedInTimeOrder) {
  VerdictBuilder b = builder();
  for (std::uint64_t t = 0; t <= 10 * kSecond; t += kSecond / 10) b.add_row(t, {true, true}, kNan, 0, {kNan});
  b.add_event({7.0, "supervisor_reset", "ir_nis"});
  b.add_event({3.0, "fusion_timeout_reset", "x"});
  const auto r = b.finish();
  EXPECT_EQ(r.verdict, Verdict::kDegraded);
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].t_s, 3.0);
  const std::string json = r.json().str();
  EXPECT_NE(json.find("\"verdict\": \"degraded\""), std::string::npos) << json;
  EXPECT_NE(json.find("supervisor_reset"), std::string::npos);
}

}  // namespace
}  // namespace quadnav::estimation
