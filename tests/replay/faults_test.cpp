// Fault injection (issue 7 items 3 and 7): each fault of the scenario's `faults:` list on a short
// simulated flight (sim::fly_in_memory + replay::run_estimate, the full filter with its gates,
// the IR plausibility check and the divergence supervisor on). For each: the bad data is rejected
// or down-weighted (its counter > 0), the position and attitude errors stay within a bound during
// the fault, and within the fault-free run's error (+ a margin) a stated time after it.
// The bounds are the measured figures (docs/reliability.md, "Faults") with a margin.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav {
namespace {

using sensors::Fault;
using sensors::FaultType;

constexpr double kFlight_s = 20.0;
constexpr double kStart_s = 8.0;      // every fault starts here (time since release)
constexpr double kDuration_s = 3.0;
constexpr double kRecovery_s = 3.0;   // stated recovery time after the fault's end

sim::Scenario base_scenario() {
  sim::Scenario s = sim::default_scenario();
  s.duration_s = kFlight_s;
  s.seed = 7;
  return s;
}

replay::EstimateConfig robust_config() {
  replay::EstimateConfig c;
  c.filter = replay::FilterKind::kFull;
  c.full_tuning.mag_gate = {true, 0.999};
  for (auto& g : c.full_tuning.ir_gates) g = {true, 0.999};
  c.faults.ir_min_m = 0.2;  // the Sharp sensors' union range (table 7-2)
  c.faults.ir_max_m = 5.5;
  c.faults.supervisor.enabled = true;
  return c;
}

struct Errors {
  double during_pos_m{0}, during_att_rad{0};  // max over the fault window
  double after_pos_m{0}, after_att_rad{0};    // max from end + kRecovery_s to the flight's end
  double end_pos_m{0}, end_att_rad{0};        // max over the flight's last 2 s
};

struct Outcome {
  replay::EstimateRun run;
  sim::FlightLog log;
  sensors::FaultCounters injected;
  Errors err;
};

Errors errors_of(const replay::EstimateRun& run, const records::ReferenceLog& truth, double start_s, double end_s) {
  Errors e;
  using estimation::kNavPhi;
  using estimation::kNavX;
  for (const auto& row : run.rows) {
    const double t = row[0];
    const records::ReferenceRow* ref = truth.at(math::to_microseconds(t));
    if (ref == nullptr) continue;
    const Eigen::Vector3d p(row[1 + kNavX], row[2 + kNavX], row[3 + kNavX]);
    const double pe = (p - *ref->position_ned_m).norm();
    double ae = 0.0;
    for (int a = 0; a < 3; ++a) ae = std::max(ae, std::abs(math::wrap_pi(row[1 + kNavPhi + a] - (*ref->euler_rad)(a))));
    // Scenario times count from the release; the in-memory flight has no hold, so t is that time.
    if (t >= start_s && t < end_s) {
      e.during_pos_m = std::max(e.during_pos_m, pe);
      e.during_att_rad = std::max(e.during_att_rad, ae);
    }
    if (t >= end_s + kRecovery_s) {
      e.after_pos_m = std::max(e.after_pos_m, pe);
      e.after_att_rad = std::max(e.after_att_rad, ae);
    }
    if (t >= kFlight_s - 2.0) {
      e.end_pos_m = std::max(e.end_pos_m, pe);
      e.end_att_rad = std::max(e.end_att_rad, ae);
    }
  }
  return e;
}

Outcome fly(const std::vector<Fault>& faults, const replay::EstimateConfig& config = robust_config()) {
  sim::Scenario s = base_scenario();
  s.faults.faults = faults;
  Outcome o;
  {
    sim::Simulator sim_for_counters(s);  // same seed: the same injected faults as fly_in_memory's
    sim_for_counters.run();
    o.injected = sim_for_counters.fault_counters();
  }
  o.log = sim::fly_in_memory(s);
  o.run = replay::run_estimate(o.log.sensors, config, &o.log.truth);
  o.err = errors_of(o.run, o.log.truth, kStart_s, kStart_s + kDuration_s);
  return o;
}

const Outcome& baseline() {
  static const Outcome o = fly({});
  return o;
}

Fault fault(FaultType type, int ir_sensor = 0) {
  Fault f;
  f.type = type;
  f.ir_sensor = ir_sensor;
  f.start_s = kStart_s;
  f.duration_s = kDuration_s;
  return f;
}

const replay::KindStats& kind(const replay::EstimateRun& run, const std::string& name) {
  for (const auto& k : run.summary.measurements) {
    if (k.name == name) return k;
  }
  throw std::runtime_error("no kind " + name);
}

void print(const char* name, const Outcome& o) {
  std::printf("[fault %-16s] during: pos %.3f m att %.4f rad | after +%.0f s: pos %.3f m att %.4f rad | "
              "resets %zu\n",
              name, o.err.during_pos_m, o.err.during_att_rad, kRecovery_s, o.err.after_pos_m,
              o.err.after_att_rad, o.run.summary.faults.resets.size());
}

// During the fault: within `pos_m` / `att_rad` (the fault-free run's maxima over the same window
// are 0.08 m / 0.058 rad, the yaw of the thesis tuning); after the recovery time: within the
// fault-free run's error over the same window plus 0.05 m / 0.01 rad.
void expect_bounded(const Outcome& o, double pos_m, double att_rad) {
  const Errors& b = baseline().err;
  EXPECT_LT(o.err.during_pos_m, pos_m);
  EXPECT_LT(o.err.during_att_rad, att_rad);
  EXPECT_TRUE(o.run.summary.faults.resets.empty());
  EXPECT_LT(o.err.after_pos_m, b.after_pos_m + 0.05) << "fault-free " << b.after_pos_m;
  EXPECT_LT(o.err.after_att_rad, b.after_att_rad + 0.01) << "fault-free " << b.after_att_rad;
}

TEST(Faults, BaselineHasNoFaultCountsAndNoReset) {
  const Outcome& o = baseline();
  print("none", o);
  const auto& f = o.run.summary.faults;
  EXPECT_EQ(f.imu.gyro_clipped, 0u);
  EXPECT_EQ(f.imu.acc_clipped, 0u);
  EXPECT_EQ(f.imu.gaps, 0u);
  EXPECT_LE(f.ir_out_of_range, 5u);  // noise takes a near-range reading below 0.2 m now and then
  EXPECT_EQ(f.time_backwards_rows, 0u);
  EXPECT_TRUE(f.resets.empty());
  EXPECT_EQ(o.injected.gyro_clamped + o.injected.acc_clamped, 0u);  // the limits are never reached
  EXPECT_LT(o.err.during_pos_m, 0.3);
  // The JSON carries the counters.
  const std::string j = o.run.summary.json().str();
  for (const char* key : {"\"faults\"", "\"gyro_clipped\"", "\"imu_gaps\"", "\"supervisor\"", "\"resets\""}) {
    EXPECT_NE(j.find(key), std::string::npos) << key;
  }
}

TEST(Faults, IrDeadIsMissingDataAndTheOthersCarryThePosition) {
  const Outcome o = fly({fault(FaultType::kIrDead, 0)});
  print("ir_dead X1", o);
  EXPECT_GT(o.injected.ir_removed, 150u);  // ~70 Hz x 3 s
  EXPECT_LT(kind(o.run, "ir_x1").accepted + 150, kind(baseline().run, "ir_x1").accepted);
  expect_bounded(o, 0.15, 0.09);
}

TEST(Faults, IrStuckIsRejectedByTheGate) {
  Fault f = fault(FaultType::kIrStuck, 4);  // Z1 (down) stuck at 0.6 m while flying at ~1.5 m
  f.value_m = 0.6;
  const Outcome o = fly({f});
  print("ir_stuck Z1", o);
  EXPECT_GT(o.injected.ir_replaced, 50u);
  EXPECT_GT(kind(o.run, "ir_z1").rejected, 50u);
  expect_bounded(o, 0.15, 0.09);
}

TEST(Faults, IrSpikesAreRejectedByTheGate) {
  Fault f = fault(FaultType::kIrSpikes, 2);  // Y1
  f.probability = 0.3;
  f.size_m = 1.0;
  const Outcome o = fly({f});
  print("ir_spikes Y1", o);
  EXPECT_GT(o.injected.ir_spikes, 30u);
  EXPECT_GT(kind(o.run, "ir_y1").rejected, o.injected.ir_spikes / 2);
  expect_bounded(o, 0.15, 0.09);
}

TEST(Faults, IrOutOfRangeIsRefusedBeforeTheGate) {
  Fault f = fault(FaultType::kIrOutOfRange, 1);  // X2 reads 9 m (beyond the GP2Y0A700K0F's 5.5 m)
  f.value_m = 9.0;
  const Outcome o = fly({f});
  print("ir_out_of_range", o);
  EXPECT_GT(o.injected.ir_replaced, 150u);
  EXPECT_GE(o.run.summary.faults.ir_out_of_range, o.injected.ir_replaced);
  EXPECT_LE(o.run.summary.faults.ir_out_of_range, o.injected.ir_replaced + baseline().run.summary.faults.ir_out_of_range + 3);
  expect_bounded(o, 0.15, 0.09);
}

TEST(Faults, NearbyMagnetIsRejectedByTheMagGate) {
  Fault f = fault(FaultType::kMagMagnet);
  f.field_body = {0.4, 0.0, 0.2};  // 45 % of the earth field
  const Outcome o = fly({f});
  print("mag_magnet", o);
  EXPECT_GT(o.injected.mag_disturbed, 250u);
  EXPECT_GT(kind(o.run, "mag").rejected, 200u);
  expect_bounded(o, 0.15, 0.15);
}

TEST(Faults, ThrottleFieldIsRejectedByTheMagGate) {
  Fault f = fault(FaultType::kMagThrottle);
  f.field_body = {0.0, 0.8, 0.0};  // at full throttle 80 % of the earth field
  const Outcome o = fly({f});
  print("mag_throttle", o);
  EXPECT_GT(o.injected.mag_disturbed, 250u);
  EXPECT_GT(kind(o.run, "mag").rejected, 200u);
  expect_bounded(o, 0.15, 0.15);
}

// A hit on a hub (a torque pulse about z) spins the vehicle past the IDG-300's 500 deg/s: the
// sensor limits clamp the gyro and the filter flags exactly those samples (|r| at the limit).
Outcome fly_hit(const sim::Disturbance& hit, const replay::EstimateConfig& config = robust_config()) {
  sim::Scenario s = base_scenario();
  s.disturbances.push_back(hit);
  Outcome o;
  {
    sim::Simulator counter(s);
    counter.run();
    o.injected = counter.fault_counters();
  }
  o.log = sim::fly_in_memory(s);
  o.run = replay::run_estimate(o.log.sensors, config, &o.log.truth);
  const double start_s = math::to_seconds(hit.start_us);
  o.err = errors_of(o.run, o.log.truth, start_s, start_s + kDuration_s);
  return o;
}

TEST(Faults, GyroSaturationIsFlaggedAndItsAxisDownWeighted) {
  const sim::Disturbance hit =
      sim::torque_pulse({0.0, 0.0, 1.0}, math::to_microseconds(kStart_s), math::duration_us(0.15));
  const Outcome o = fly_hit(hit);
  print("gyro_saturation", o);
  EXPECT_GT(o.injected.gyro_clamped, 5u);
  EXPECT_EQ(o.run.summary.faults.imu.gyro_clipped, o.injected.gyro_clamped);
  // Without the flag the clipped yaw rate is integrated as if true.
  replay::EstimateConfig plain = robust_config();
  plain.full_tuning.imu_guard.enabled = false;
  const Outcome u = fly_hit(hit, plain);
  print("gyro_sat unflagged", u);
  EXPECT_LT(o.err.during_att_rad, 0.1);  // measured 0.064 rad (unflagged 0.168 rad)
  EXPECT_LT(o.err.during_att_rad, 0.75 * u.err.during_att_rad);
  EXPECT_LT(o.err.during_pos_m, 0.15);
  EXPECT_LT(o.err.after_pos_m, baseline().err.after_pos_m + 0.05);
  EXPECT_LT(o.err.after_att_rad, baseline().err.after_att_rad + 0.01);
}

// A hit from below (an upward force pulse of 30 N for 0.08 s, the vehicle rises 0.7 m) takes the
// specific force far past the ADXL330's 3 g: the clamped samples understate the climb.
TEST(Faults, AccelerometerClippingIsFlaggedAndDownWeighted) {
  sim::Disturbance hit;
  hit.start_us = math::to_microseconds(kStart_s);
  hit.duration_us = math::duration_us(0.08);
  hit.wrench.force_body_N = {0.0, 0.0, -30.0};
  const Outcome o = fly_hit(hit);
  print("acc_clipping", o);
  EXPECT_GT(o.injected.acc_clamped, 5u);
  EXPECT_EQ(o.run.summary.faults.imu.acc_clipped, o.injected.acc_clamped);
  // Without the flag the clamped specific force is integrated as if true.
  replay::EstimateConfig plain = robust_config();
  plain.full_tuning.imu_guard.enabled = false;
  const Outcome u = fly_hit(hit, plain);
  print("acc_clip unflagged", u);
  EXPECT_LT(o.err.during_pos_m, 0.25);  // measured 0.195 m (unflagged 0.312 m)
  EXPECT_LT(o.err.during_pos_m, 0.75 * u.err.during_pos_m);
  EXPECT_LT(o.err.during_att_rad, 0.09);
  EXPECT_LT(o.err.after_pos_m, baseline().err.after_pos_m + 0.05);
  EXPECT_LT(o.err.after_att_rad, baseline().err.after_att_rad + 0.01);
}

TEST(Faults, DroppedImuSamplesAreAGapPredictedAcross) {
  Fault f = fault(FaultType::kImuDrop);
  f.duration_s = 0.3;  // 30 samples at 100 Hz
  const Outcome o = fly({f});
  print("imu_drop", o);
  EXPECT_GE(o.injected.imu_dropped, 29u);
  EXPECT_GE(o.run.summary.faults.imu.gaps, 1u);
  EXPECT_NEAR(o.run.summary.faults.imu.max_gap_s, 0.3, 0.03);
  const Errors e = errors_of(o.run, o.log.truth, kStart_s, kStart_s + f.duration_s);
  EXPECT_LT(e.during_pos_m, 0.15);  // measured 0.081 m / 0.068 rad
  EXPECT_LT(e.during_att_rad, 0.1);
  EXPECT_LT(o.err.after_pos_m, baseline().err.after_pos_m + 0.05);
}

TEST(Faults, TimeJumpIsAGapThenOldRowsAreSkipped) {
  Fault f = fault(FaultType::kTimeJump);
  f.jump_s = 0.5;  // the log's clock runs 0.5 s ahead for 3 s, then jumps back
  const Outcome o = fly({f});
  print("time_jump", o);
  EXPECT_GT(o.injected.time_shifted, 400u);  // sample times in 3 s
  // The 0.5-s jump is an IMU gap beyond dead_reckoning_gap_s (0.5 s, the robust profile): dead
  // reckoning ends and the filter re-initialises from the measurements after it.
  EXPECT_EQ(o.run.summary.faults.dead_reckoning_ends, 1u);
  EXPECT_GT(o.run.summary.faults.time_backwards_rows, 50u);  // the rows of the 0.5 s replayed
  // During the window the time stamps are wrong by 0.5 s, so the error against the truth at the
  // stamped time is ~ the speed x 0.5 s. The one reset is the re-initialisation after the jump.
  EXPECT_LT(o.err.during_pos_m, 0.2);
  EXPECT_LT(o.err.during_att_rad, 0.15);
  ASSERT_EQ(o.run.summary.faults.resets.size(), 1u);
  EXPECT_EQ(o.run.summary.faults.resets[0].reason, "dead_reckoning_ended");
  EXPECT_LT(o.err.after_pos_m, baseline().err.after_pos_m + 0.05);
  EXPECT_LT(o.err.after_att_rad, baseline().err.after_att_rad + 0.01);
}

// The supervisor: a huge stuck IR value with the gates and the plausibility check off pushes the
// estimate out of the room; the supervisor re-initialises it and reports it.
TEST(Faults, SupervisorResetsWhenAStuckRangePushesTheStateOutOfTheRoom) {
  Fault f = fault(FaultType::kIrStuck, 0);  // X1 stuck at 30 m
  f.value_m = 30.0;
  replay::EstimateConfig open = robust_config();
  open.full_tuning.mag_gate.enabled = false;
  for (auto& g : open.full_tuning.ir_gates) g.enabled = false;
  open.faults.ir_min_m = -HUGE_VAL;
  open.faults.ir_max_m = HUGE_VAL;
  open.faults.supervisor.enabled = false;
  const Outcome lost = fly({f}, open);
  print("stuck 30 m, no sup", lost);
  EXPECT_GT(lost.err.during_pos_m, 2.0);  // the fault does push the state out

  open.faults.supervisor.enabled = true;
  const Outcome o = fly({f}, open);
  print("stuck 30 m, sup", o);
  const auto& resets = o.run.summary.faults.resets;
  ASSERT_FALSE(resets.empty());
  EXPECT_EQ(resets.front().reason, "position_outside_room");
  EXPECT_GE(resets.front().t_s, kStart_s);
  EXPECT_LT(resets.front().t_s, kStart_s + kDuration_s);
  // The last may follow the fault's end by the supervisor's min_interval_s (the state still outside).
  for (const auto& r : resets) {
    EXPECT_LT(r.t_s, kStart_s + kDuration_s + open.faults.supervisor.min_interval_s + 0.5) << "reset long after";
  }
  const std::string j = o.run.summary.json().str();
  EXPECT_NE(j.find("\"reason\": \"position_outside_room\""), std::string::npos) << j;
  // After the fault the supervised filter is back to its fault-free accuracy.
  EXPECT_LT(o.err.end_pos_m, baseline().err.end_pos_m + 0.1) << "fault-free " << baseline().err.end_pos_m;
  EXPECT_LT(o.err.end_att_rad, baseline().err.end_att_rad + 0.02);
}

TEST(Faults, SupervisorResetsOnSustainedIrNis) {
  // Every IR range off by +-0.7 m for 3 s with the gates off: the IR NIS windows
  // stay far above their bound, the position stays inside the room.
  std::vector<Fault> faults;
  for (int s = 0; s < 6; ++s) {
    Fault f = fault(FaultType::kIrSpikes, s);
    f.probability = 1.0;
    f.size_m = 0.7;
    faults.push_back(f);
  }
  replay::EstimateConfig c = robust_config();
  for (auto& g : c.full_tuning.ir_gates) g.enabled = false;
  c.faults.supervisor.room_margin_m = 100.0;  // only the NIS criterion
  const Outcome o = fly(faults, c);
  print("ir nis", o);
  const auto& resets = o.run.summary.faults.resets;
  ASSERT_FALSE(resets.empty());
  EXPECT_EQ(resets.front().reason, "ir_nis");
  EXPECT_GE(resets.front().t_s, kStart_s + c.faults.supervisor.nis_hold_s);
}


// ---------------------------------------------------------------------------------------------
// The scenario keys.

const char* kMinimalYaml =
    "duration_s: 2.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n";

TEST(FaultsConfig, EveryTypeOfTheTemplateParses) {
  const sim::Scenario s = sim::load_scenario_string(std::string(kMinimalYaml) +
      "sensor_limits: {enabled: true, gyro_limit_deg_s: 250.0, acc_limit_g: 2.0}\n"
      "faults:\n"
      "  - {type: ir_dead, sensor: X1, start_s: 1.0, duration_s: 0.5}\n"
      "  - {type: ir_stuck, sensor: Z1, start_s: 1.0, duration_s: 0.5}\n"
      "  - {type: ir_spikes, sensor: Y2, start_s: 1.0, duration_s: 0.5, probability: 0.25, size_m: -0.5}\n"
      "  - {type: ir_out_of_range, sensor: Z2, start_s: 1.0, duration_s: 0.5, value_m: 9.0}\n"
      "  - {type: mag_throttle, start_s: 1.0, duration_s: 0.5, field_body: [0.0, 0.8, 0.0]}\n"
      "  - {type: mag_magnet, start_s: 1.0, duration_s: 0.5, field_body: [0.4, 0.0, 0.2]}\n"
      "  - {type: gyro_saturation, start_s: 1.0, duration_s: 0.5, limit_deg_s: 90.0}\n"
      "  - {type: acc_clipping, start_s: 1.0, duration_s: 0.5, limit_g: 0.5}\n"
      "  - {type: imu_drop, start_s: 1.0, duration_s: 0.5, probability: 0.5}\n"
      "  - {type: time_jump, start_s: 1.0, duration_s: 0.5, jump_s: -0.25}\n",
      "f.yaml");
  ASSERT_EQ(s.faults.faults.size(), 10u);
  EXPECT_NEAR(s.faults.limits.gyro_limit_rad_s, math::deg_to_rad(250.0), 1e-12);
  EXPECT_NEAR(s.faults.limits.acc_limit_m_s2, 2.0 * sensors::kGravity_m_s2, 1e-12);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(static_cast<std::size_t>(s.faults.faults[i].type), i);
  EXPECT_EQ(s.faults.faults[2].ir_sensor, 3);
  EXPECT_FALSE(s.faults.faults[1].value_m.has_value());
  EXPECT_DOUBLE_EQ(*s.faults.faults[3].value_m, 9.0);
  EXPECT_DOUBLE_EQ(s.faults.faults[2].size_m, -0.5);
  EXPECT_NEAR(s.faults.faults[6].limit, math::deg_to_rad(90.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.faults.faults[9].jump_s, -0.25);
  EXPECT_DOUBLE_EQ(s.faults.faults[8].probability, 0.5);
}

TEST(FaultsConfig, BadEntriesNameTheKeyAndLine) {
  struct Case {
    std::string yaml, key;
    std::size_t line;
  };
  const std::vector<Case> cases = {
      {"faults:\n  - {type: ir_melted, sensor: X1, start_s: 1.0, duration_s: 1.0}\n", "faults[0].type", 6},
      {"faults:\n  - {type: ir_dead, start_s: 1.0, duration_s: 1.0}\n", "faults[0].sensor", 6},
      {"faults:\n  - {type: ir_dead, sensor: X1, start_s: 1.0}\n", "faults[0].duration_s", 6},
      {"faults:\n  - {type: ir_dead, sensor: X1, start_s: 1.0, duration_s: 1.0, jump_s: 1.0}\n", "faults[0].jump_s", 6},
      {"faults:\n  - {type: imu_drop, start_s: 1.0, duration_s: 1.0, probability: 1.5}\n", "faults[0].probability", 6},
      {"faults:\n  - {type: ir_out_of_range, sensor: X1, start_s: 1.0, duration_s: 1.0}\n", "faults[0].value_m", 6},
      {"faults:\n  - {type: mag_magnet, start_s: 1.0, duration_s: 1.0, field_body: [0.1, .nan, 0.0]}\n",
       "faults[0].field_body", 6},
      {"sensor_limits: {gyro_limit_deg_s: -1.0}\n", "sensor_limits.gyro_limit_deg_s", 5},
  };
  for (const auto& c : cases) {
    try {
      (void)sim::load_scenario_string(std::string(kMinimalYaml) + c.yaml, "bad.yaml");
      ADD_FAILURE() << "accepted: " << c.yaml;
    } catch (const io::InputError& e) {
      // A bad value names its key; a missing one names its entry, and the message the key.
      const std::string leaf = c.key.substr(c.key.rfind('.') + 1);
      EXPECT_EQ(e.key().rfind(c.key.substr(0, c.key.find('.')), 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(leaf), std::string::npos) << e.what();
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.file(), "bad.yaml");
    }
  }
}

TEST(FaultsConfig, NoFaultsIsTheSameFlightBitForBit) {
  sim::Scenario a = base_scenario();
  a.duration_s = 3.0;
  sim::Scenario b = a;
  b.faults.limits.enabled = false;  // the limits are never reached by the default flight
  const sim::FlightLog la = sim::fly_in_memory(a), lb = sim::fly_in_memory(b);
  ASSERT_EQ(la.sensors.rows.size(), lb.sensors.rows.size());
  for (std::size_t i = 0; i < la.sensors.rows.size(); ++i) {
    EXPECT_EQ(la.sensors.rows[i].time_us, lb.sensors.rows[i].time_us);
    EXPECT_EQ(la.sensors.rows[i].gyro_rad_s, lb.sensors.rows[i].gyro_rad_s);
    EXPECT_EQ(la.sensors.rows[i].acc_m_s2, lb.sensors.rows[i].acc_m_s2);
    EXPECT_EQ(la.sensors.rows[i].mag, lb.sensors.rows[i].mag);
    EXPECT_EQ(la.sensors.rows[i].ir_m, lb.sensors.rows[i].ir_m);
  }
  // A fault in a sensor leaves the others' samples (their own random streams) alone.
  sim::Scenario c = a;
  Fault f = fault(FaultType::kIrSpikes, 0);
  f.start_s = 1.0;
  f.probability = 0.5;
  c.faults.faults = {f};
  const sim::FlightLog lc = sim::fly_in_memory(c);
  ASSERT_EQ(la.sensors.rows.size(), lc.sensors.rows.size());
  std::size_t changed = 0;
  for (std::size_t i = 0; i < la.sensors.rows.size(); ++i) {
    const auto& x = la.sensors.rows[i];
    const auto& y = lc.sensors.rows[i];
    // The vehicle flies on the truth, so the flight and every other sensor are unchanged.
    EXPECT_EQ(x.gyro_rad_s, y.gyro_rad_s);
    EXPECT_EQ(x.ir_m[1], y.ir_m[1]);
    if (x.ir_m[0] != y.ir_m[0]) ++changed;
  }
  EXPECT_GT(changed, 10u);
}

}  // namespace
}  // namespace quadnav

