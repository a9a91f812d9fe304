// The divergence supervisor's reset (estimation/supervisor.hpp): it reads the averaged
// accelerometer as gravity, so a window that is no gravity (the vehicle falls or turns over) is
// not reset from; the re-initialisation after an IMU gap waits for one that is.

#include "quadnav/estimation/supervisor.hpp"

#include <array>
#include <limits>
#include <optional>

#include <gtest/gtest.h>

#include "quadnav/estimation/observability.hpp"

namespace quadnav::estimation {
namespace {

constexpr std::uint64_t kSecond = 1'000'000;
using Ranges = std::array<std::optional<double>, math::kIrSensorCount>;

// 0.2 s of samples at 100 Hz: the accelerometer reading `acc`, the field of a level vehicle
// heading north, X1 2 m from its wall.
void feed(DivergenceSupervisor& s, std::uint64_t from_us, const FullFilter& f, const Eigen::Vector3d& acc) {
  Ranges ir{};
  ir[0] = 2.0;
  for (std::uint64_t t = from_us; t <= from_us + kSecond / 5; t += kSecond / 100) {
    s.add_measurements(t, acc, f.mag_reference_ned(), ir);
  }
}

FullFilter outside_the_room() {
  FullFilter f;
  FullFilter::State x = FullFilter::State::Zero();
  x.segment<3>(kNavX) = Eigen::Vector3d(10.0, 2.0, -1.0);  // 6 m beyond the x wall
  f.initialise(0, x, FullFilter::Covariance::Identity() * 0.01);
  return f;
}

TEST(Supervisor, ResetsFromAnAccelerometerThatReadsGravity) {
  SupervisorConfig c;
  c.enabled = true;
  FullFilter f = outside_the_room();
  DivergenceSupervisor s(c, f.setup().room);
  feed(s, 0, f, Eigen::Vector3d(0.0, 0.0, -f.setup().gravity_m_s2 + 1.0));  // 1 m/s^2 off: gravity
  const auto reset = s.check_and_reset(kSecond / 5, f);
  ASSERT_TRUE(reset.has_value());
  EXPECT_EQ(reset->reason, "position_outside_room");
  EXPECT_EQ(f.initialisations(), 2u);
  EXPECT_TRUE(s.skipped().empty());
}

TEST(Supervisor, DoesNotResetTheTiltFromAnAccelerometerThatIsNoGravity) {
  SupervisorConfig c;
  c.enabled = true;
  FullFilter f = outside_the_room();
  DivergenceSupervisor s(c, f.setup().room);
  feed(s, 0, f, Eigen::Vector3d(0.0, 0.0, -2.0));  // near free fall
  EXPECT_FALSE(s.check_and_reset(kSecond / 5, f).has_value());
  EXPECT_EQ(f.initialisations(), 1u);  // the state is kept (and flagged by the validity rules)
  ASSERT_EQ(s.skipped().size(), 1u);
  EXPECT_EQ(s.skipped()[0].reason, "position_outside_room");
  EXPECT_NE(s.skipped()[0].why.find("accelerometer"), std::string::npos) << s.skipped()[0].why;
  // The re-initialisation after an IMU gap is not made either, and not counted as skipped: it is
  // tried again with the next window ...
  EXPECT_FALSE(s.reinitialise(kSecond / 5, f, kAllIr, "dead_reckoning_ended").has_value());
  EXPECT_EQ(s.skipped().size(), 1u);
  // ... which reads gravity.
  feed(s, kSecond, f, Eigen::Vector3d(0.0, 0.0, -f.setup().gravity_m_s2));
  EXPECT_TRUE(s.reinitialise(kSecond + kSecond / 5, f, kAllIr, "dead_reckoning_ended").has_value());
  EXPECT_EQ(f.initialisations(), 2u);
  // An infinite tolerance resets from any window.
  c.reinit_acc_tolerance_m_s2 = std::numeric_limits<double>::infinity();
  FullFilter g = outside_the_room();
  DivergenceSupervisor open(c, g.setup().room);
  feed(open, 0, g, Eigen::Vector3d(0.0, 0.0, -2.0));
  EXPECT_TRUE(open.check_and_reset(kSecond / 5, g).has_value());
}

}  // namespace
}  // namespace quadnav::estimation
