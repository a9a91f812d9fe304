// One disturbance type in integer microseconds (issue 13 item 5): the half-open interval, the
// sum of overlapping pulses, the hub hit's r x F, the scenario's seconds converted once at the
// YAML edge (with file/key/line errors), and the simulator's pulses delayed by the hold.

#include "quadnav/sim/disturbance.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {
namespace {

TEST(Disturbance, IsHeldOverItsHalfOpenIntervalAndOverlapsSum) {
  std::vector<Disturbance> d = {torque_pulse(Eigen::Vector3d(1.0, 0.0, 0.0), 100, 50),
                                torque_pulse(Eigen::Vector3d(0.0, 2.0, 0.0), 120, 10)};
  d[1].wrench.force_body_N = Eigen::Vector3d(0.0, 0.0, -3.0);
  EXPECT_EQ(wrench_at(d, 99).torque_body_Nm, Eigen::Vector3d::Zero());
  EXPECT_EQ(wrench_at(d, 100).torque_body_Nm, Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(wrench_at(d, 119).force_body_N, Eigen::Vector3d::Zero());
  EXPECT_EQ(wrench_at(d, 120).torque_body_Nm, Eigen::Vector3d(1.0, 2.0, 0.0));
  EXPECT_EQ(wrench_at(d, 129).force_body_N, Eigen::Vector3d(0.0, 0.0, -3.0));
  EXPECT_EQ(wrench_at(d, 130).torque_body_Nm, Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(wrench_at(d, 149).torque_body_Nm, Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(wrench_at(d, 150).torque_body_Nm, Eigen::Vector3d::Zero());  // [start, start + duration)
  EXPECT_EQ(d[0].end_us(), 150u);
}

TEST(Disturbance, HubHitIsTheForceAtTheHub) {
  const vehicle::VehicleParams p;
  const Disturbance w = hub_hit(p, 1, Eigen::Vector3d(0.0, 0.0, 10.0), 5, 7);
  EXPECT_EQ(w.start_us, 5u);
  EXPECT_EQ(w.duration_us, 7u);
  // r = (0, l, -h), F = (0, 0, F): r x F = (l F, 0, 0), positive roll.
  EXPECT_NEAR(w.wrench.torque_body_Nm(0), p.arm_length_m * 10.0, 1e-12);
  EXPECT_NEAR(w.wrench.torque_body_Nm(1), 0.0, 1e-12);
  EXPECT_NEAR(w.wrench.torque_body_Nm(2), 0.0, 1e-12);
  EXPECT_EQ(w.wrench.force_body_N, Eigen::Vector3d(0.0, 0.0, 10.0));
  const Disturbance front = hub_hit(p, 0, Eigen::Vector3d(0.0, 0.0, 10.0), 0, 1);
  EXPECT_NEAR(front.wrench.torque_body_Nm(1), -p.arm_length_m * 10.0, 1e-12);  // nose down
  EXPECT_THROW((void)hub_hit(p, 4, Eigen::Vector3d::Zero(), 0, 1), std::invalid_argument);
}

TEST(Disturbance, BadEntriesAreRejectedByIndex) {
  auto message = [](const std::vector<Disturbance>& d) {
    try {
      validate(d);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const Disturbance ok = torque_pulse(Eigen::Vector3d(1.0, 0.0, 0.0), 10, 5);
  EXPECT_EQ(message({ok}), "no exception");
  EXPECT_EQ(message({ok, torque_pulse(Eigen::Vector3d::Zero(), 10, 0)}), "disturbances[1].duration_us must be > 0");
  Disturbance late = ok;
  late.start_us = std::numeric_limits<std::uint64_t>::max() - 2;
  EXPECT_NE(message({late}).find("disturbances[0].start_us"), std::string::npos);
  Disturbance nan = ok;
  nan.wrench.force_body_N(2) = std::nan("");
  EXPECT_NE(message({nan}).find("disturbances[0].wrench.force_body_N"), std::string::npos);
}

const std::string kBase = "duration_s: 1.0\ntrajectory:\n  waypoints:\n    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3}\n";

TEST(Disturbance, ScenarioSecondsBecomeWholeMicrosecondsAtTheEdge) {
  const Scenario s = load_scenario_string(
      kBase + "disturbances:\n  - {start_s: 0.25, duration_s: 0.0200004, force_body_N: [0, 0, 1], torque_body_Nm: [0.5, 0, 0]}\n"
              "  - {start_s: 0.3, duration_s: 0.0000015}\n",
      "d.yaml");
  ASSERT_EQ(s.disturbances.size(), 2u);
  EXPECT_EQ(s.disturbances[0].start_us, 250'000u);
  EXPECT_EQ(s.disturbances[0].duration_us, 20'000u);  // rounded to the nearest microsecond
  EXPECT_EQ(s.disturbances[0].wrench.force_body_N, Eigen::Vector3d(0.0, 0.0, 1.0));
  EXPECT_EQ(s.disturbances[0].wrench.torque_body_Nm, Eigen::Vector3d(0.5, 0.0, 0.0));
  EXPECT_EQ(s.disturbances[1].start_us, 300'000u);
  EXPECT_EQ(s.disturbances[1].duration_us, 2u);

  auto error = [](const std::string& yaml) -> io::InputError {
    try {
      (void)load_scenario_string(yaml, "d.yaml");
    } catch (const io::InputError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for\n" << yaml;
    return io::InputError("", 0, "", "");
  };
  const io::InputError negative = error(kBase + "disturbances:\n  - {start_s: -1.0, duration_s: 0.1}\n");
  EXPECT_EQ(negative.file(), "d.yaml");
  EXPECT_EQ(negative.line(), 6u);
  EXPECT_NE(negative.key().find("start_s"), std::string::npos);
  EXPECT_NE(error(kBase + "disturbances:\n  - {start_s: 1.0, duration_s: 0.0}\n").key().find("duration_s"),
            std::string::npos);
  EXPECT_NE(error(kBase + "disturbances:\n  - {start_s: 1.0, duration_s: 0.0000004}\n").key().find("duration_s"),
            std::string::npos);  // rounds to 0 us
  EXPECT_NE(error(kBase + "disturbances:\n  - {start_s: 1.0e300, duration_s: 1.0}\n").key().find("start_s"),
            std::string::npos);  // beyond math::kMaxTime_s
  EXPECT_NE(error(kBase + "disturbances:\n  - {start_s: 1.0, duration_s: 0.1, torque: [1, 0, 0]}\n").key().find("torque"),
            std::string::npos);  // unknown key
}

// A source that holds the vehicle for hold_us and otherwise flies on the truth.
class HeldTruth final : public StateSource {
 public:
  explicit HeldTruth(std::uint64_t hold_us) : hold_us_(hold_us) {}
  void observe(std::uint64_t t, const vehicle::VehicleState& x, const records::SensorSample& s) override {
    truth_.observe(t, x, s);
  }
  control::NavState nav_state(std::uint64_t t) const override { return truth_.nav_state(t); }
  std::uint64_t hold_us() const override { return hold_us_; }

 private:
  TruthSource truth_;
  std::uint64_t hold_us_;
};

TEST(Disturbance, SimulatorDelaysThePulsesByTheHold) {
  // A roll pulse at 0.2 s (scenario time): with a 0.5-s hold it acts from 0.7 s of simulated time.
  Scenario s = default_scenario();
  s.duration_s = 0.4;
  s.waypoints = {{0.0, s.initial.position_ned_m, 0.0}};
  s.disturbances = {torque_pulse(Eigen::Vector3d(1.0, 0.0, 0.0), 200'000, 20'000)};
  auto roll_rate_at = [&](std::uint64_t hold_us, std::uint64_t t_us) {
    Simulator sim(s, std::make_unique<HeldTruth>(hold_us));
    while (sim.time_us() < t_us) sim.step();
    return sim.truth().rate_body_rad_s(0);
  };
  EXPECT_LT(std::abs(roll_rate_at(0, 200'000)), 1e-6);
  EXPECT_GT(roll_rate_at(0, 202'000), 0.1);  // 1 N m on I_xx for 2 ms
  EXPECT_LT(std::abs(roll_rate_at(500'000, 700'000)), 1e-6);
  EXPECT_GT(roll_rate_at(500'000, 702'000), 0.1);
  EXPECT_NEAR(roll_rate_at(500'000, 702'000), roll_rate_at(0, 202'000), 1e-9);  // the same flight, 0.5 s later
}

}  // namespace
}  // namespace quadnav::sim
