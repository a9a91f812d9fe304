// Closed-loop flights of the complete model with the Table 4-1 controller (issue 2, item 7).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {
namespace {

using math::deg_to_rad;
using math::rad_to_deg;

// Figure 4-7: hover from 10 deg roll, pitch and yaw and 0.5 m offsets in x, y, z.
Scenario hover_from_offsets() {
  Scenario s = default_scenario();
  s.name = "hover-figure-4-7";
  const Eigen::Vector3d target(2.0, 2.0, -2.0);
  s.waypoints = {{0.0, target, 0.0}};
  s.initial.position_ned_m = target + Eigen::Vector3d(0.5, 0.5, 0.5);
  s.initial.euler_rad = Eigen::Vector3d::Constant(deg_to_rad(10.0));
  s.duration_s = 10.0;
  return s;
}

TEST(ClosedLoop, HoverFromFigure47OffsetsSettlesWithin10s) {
  const Scenario s = hover_from_offsets();
  ASSERT_EQ(s.vehicle.fidelity, vehicle::ModelFidelity::kComplete);
  Simulator sim(s);
  sim.run();
  const auto& x = sim.truth();
  const Eigen::Vector3d err = x.position_ned_m - s.waypoints[0].position_ned_m;
  const Eigen::Vector3d eul = vehicle::euler_rad(x);
  RecordProperty("final_position_error_m", std::to_string(err.norm()));
  EXPECT_LT(err.cwiseAbs().maxCoeff(), 0.01) << "position error after 10 s: " << err.transpose();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(rad_to_deg(math::wrap_pi(eul(i)))), 0.5) << "angle " << i << " after 10 s";
  }
}

TEST(ClosedLoop, HoverWithoutControlFallsOrTips) {
  // The open loop is unstable (ch. 4): the same start with all gains zero does not settle.
  Scenario s = hover_from_offsets();
  for (auto* pid : {&s.controller.roll, &s.controller.pitch, &s.controller.yaw, &s.controller.x,
                    &s.controller.y, &s.controller.z}) {
    pid->kp = pid->ki = pid->kd = 0.0;
  }
  s.duration_s = 3.0;
  Simulator sim(s);
  sim.run();
  EXPECT_GT((sim.truth().position_ned_m - s.waypoints[0].position_ned_m).norm(), 0.5);
}

TEST(ClosedLoop, DefaultFlightTracksItsInterpolatedReference) {
  const Scenario s = default_scenario();
  const FlightSummary sum = fly(s, "");
  RecordProperty("tracking_rms_m", std::to_string(sum.tracking_rms_m));
  EXPECT_LT(sum.tracking_rms_m, 0.10);
  EXPECT_LT(sum.final_error_m, 0.05);
  EXPECT_EQ(sum.truth_rows, 6001u);  // 100 Hz over 60 s, both ends
  EXPECT_EQ(sum.controller_ticks, 6000u);
  EXPECT_EQ(sum.saturated_ticks, 0u);
}

TEST(ClosedLoop, SimplifiedModelAlsoFliesTheDefaultFlight) {
  Scenario s = default_scenario();
  s.vehicle.fidelity = vehicle::ModelFidelity::kSimplified;
  const FlightSummary sum = fly(s, "");
  EXPECT_LT(sum.tracking_rms_m, 0.10);
}

TEST(ClosedLoop, ControllerRateThatDoesNotDivideThePhysicsRate) {
  // 381 Hz (the onboard filter rate): ticks at floor(k 1e6 / 381) us, each at the first
  // physics step at or after it: 381 ticks per simulated second, no drift.
  Scenario s = hover_from_offsets();
  s.rates.controller_hz = 381.0;
  s.duration_s = 2.0;
  Simulator sim(s);
  sim.run();
  EXPECT_EQ(sim.controller_ticks(), 762u);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

TEST(ClosedLoop, SameSeedSameFilesBitForBit) {
  const auto base = std::filesystem::temp_directory_path() / "quadnav_sim_determinism";
  std::filesystem::remove_all(base);
  Scenario s = default_scenario();
  s.duration_s = 8.0;
  for (const char* run : {"a", "b"}) {
    std::filesystem::create_directories(base / run);
    fly(s, (base / run).string());
  }
  s.seed = 2;
  std::filesystem::create_directories(base / "c");
  fly(s, (base / "c").string());
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv"}) {
    const std::string a = slurp(base / "a" / f);
    EXPECT_GT(a.size(), 1000u) << f;
    EXPECT_EQ(a, slurp(base / "b" / f)) << f;
  }
  EXPECT_NE(slurp(base / "a" / "sensors.csv"), slurp(base / "c" / "sensors.csv"));
  std::filesystem::remove_all(base);
}

TEST(Scenario, TemplateInConfigsIsTheBuiltInDefault) {
  // configs/scenario.yaml promises to be the default flight: the same flight, bit for bit.
  const Scenario file = load_scenario(QUADNAV_SOURCE_DIR "/configs/scenario.yaml");
  const Scenario builtin = default_scenario();
  const auto base = std::filesystem::temp_directory_path() / "quadnav_sim_template";
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base / "file");
  std::filesystem::create_directories(base / "builtin");
  Scenario f = file, b = builtin;
  f.duration_s = b.duration_s = 20.0;
  fly(f, (base / "file").string());
  fly(b, (base / "builtin").string());
  for (const char* name : {"truth.csv", "commands.csv", "sensors.csv"}) {
    EXPECT_EQ(slurp(base / "file" / name), slurp(base / "builtin" / name)) << name;
  }
  EXPECT_EQ(file.duration_s, builtin.duration_s);
  EXPECT_EQ(file.waypoints.size(), builtin.waypoints.size());
  std::filesystem::remove_all(base);
}

}  // namespace
}  // namespace quadnav::sim
