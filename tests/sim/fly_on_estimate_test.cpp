// Flying on the estimate (issue 3, item 6): the controller reads the full filter run in the loop
// on the simulated sensors, never the truth.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The figures of this file (issue 16 item 1, the supervisor's cases) were measured with the
// thesis's filter in the loop, no protections: the thesis profile. The robust default is checked
// on its own (FlyOnEstimate.TheRobustDefaultFliesAsWellAndSaysOk).
Scenario on_estimate(double duration_s = 60.0, std::uint64_t seed = 1) {
  Scenario s = default_scenario();
  s.fly_on = FlyOn::kEstimate;
  s.duration_s = duration_s;
  s.seed = seed;
  set_estimator_profile(s.estimator, estimation::Profile::kThesis);
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadnav_flyon_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A StateSource in front of an EstimatorSource that changes what it is shown: `edit` may rewrite
// the truth and the sample before they are passed on. (The sample is the log's record: the
// simulation's truth about it, true biases and walls, never reaches a StateSource.)
class EditingSource final : public StateSource {
 public:
  using Edit = std::function<void(std::uint64_t, vehicle::VehicleState&, records::SensorSample&)>;
  EditingSource(const Scenario& s, Edit edit)
      : inner_(std::make_unique<EstimatorSource>(estimator_source_config(s))), edit_(std::move(edit)) {}
  void observe(std::uint64_t time_us, const vehicle::VehicleState& truth, const records::SensorSample& sample) override {
    vehicle::VehicleState t = truth;
    records::SensorSample m = sample;
    edit_(time_us, t, m);
    inner_->observe(time_us, t, m);
  }
  control::NavState nav_state(std::uint64_t time_us) const override { return inner_->nav_state(time_us); }
  std::uint64_t hold_us() const override { return inner_->hold_us(); }

 private:
  std::unique_ptr<EstimatorSource> inner_;
  Edit edit_;
};

// The true positions at every physics step and the commands of a run.
struct Trace {
  std::vector<Eigen::Vector3d> position;
  std::vector<Eigen::Vector4d> command;
};

Trace trace(Simulator& sim) {
  Trace t;
  SimObservers obs;
  obs.command = [&t](const CommandRecord& r) { t.command.push_back(r.output.rotor_speed_cmd_rad_s); };
  while (sim.time_us() < sim.end_time_us()) {
    t.position.push_back(sim.truth().position_ned_m);
    sim.step(obs);
  }
  return t;
}

TEST(FlyOnEstimate, DefaultFlightCompletesWithinTheMeasuredBounds) {
  const FlightSummary truth_flown = fly(default_scenario(), "");
  const FlightSummary est = fly(on_estimate(), "");
  Scenario table41 = on_estimate();
  table41.controller_on_estimate.enabled = false;  // the Table 4-1 loops on the estimate (the first version)
  const FlightSummary old = fly(table41, "");
  RecordProperty("truth_flown_tracking_rms_m", std::to_string(truth_flown.tracking_rms_m));
  RecordProperty("truth_flown_tracking_max_m", std::to_string(truth_flown.tracking_max_m));
  RecordProperty("estimate_flown_tracking_rms_m", std::to_string(est.tracking_rms_m));
  RecordProperty("estimate_flown_tracking_max_m", std::to_string(est.tracking_max_m));
  RecordProperty("estimate_position_rmse_m", std::to_string(est.estimate_position_rmse_m));
  RecordProperty("estimate_position_max_m", std::to_string(est.estimate_position_max_m));
  RecordProperty("estimate_attitude_rmse_deg", std::to_string(math::rad_to_deg(est.estimate_attitude_rmse_rad)));
  RecordProperty("estimate_attitude_max_deg", std::to_string(math::rad_to_deg(est.estimate_attitude_max_rad)));
  RecordProperty("final_error_m", std::to_string(est.final_error_m));
  std::printf("figure: truth-flown tracking rms %.4f m max %.4f m final %.4f m | estimate-flown tracking rms %.4f m max "
              "%.4f m, final %.4f m | estimate rmse %.4f m (max %.4f m), %.3f deg (max %.3f deg) | saturated %llu\n",
              truth_flown.tracking_rms_m, truth_flown.tracking_max_m, truth_flown.final_error_m, est.tracking_rms_m,
              est.tracking_max_m, est.final_error_m, est.estimate_position_rmse_m, est.estimate_position_max_m,
              math::rad_to_deg(est.estimate_attitude_rmse_rad), math::rad_to_deg(est.estimate_attitude_max_rad),
              static_cast<unsigned long long>(est.saturated_ticks));
  std::printf("figure: Table 4-1 loops on the estimate (controller.on_estimate.enabled: false): tracking rms %.4f m max "
              "%.4f m final %.4f m | estimate rmse %.4f m, %.3f deg | saturated %llu\n",
              old.tracking_rms_m, old.tracking_max_m, old.final_error_m, old.estimate_position_rmse_m,
              math::rad_to_deg(old.estimate_attitude_rmse_rad), static_cast<unsigned long long>(old.saturated_ticks));
  EXPECT_EQ(est.hold_us, 1'000'000u);
  EXPECT_EQ(est.controller_ticks, truth_flown.controller_ticks);  // the same 60 s flown after the hold
  EXPECT_EQ(est.estimate_scored_rows, 6001u);
  EXPECT_GT(est.estimate_rows, 6000u);
  // The thesis reproduction, untouched: 0.047 m, 0.107 m, 0.017 m.
  EXPECT_NEAR(truth_flown.tracking_rms_m, 0.047, 0.0005);
  EXPECT_NEAR(truth_flown.tracking_max_m, 0.107, 0.0005);
  EXPECT_NEAR(truth_flown.final_error_m, 0.017, 0.0005);
  // Issue 16 item 1: <= 0.10 m RMS on the estimate (measured 0.074 m, max 0.216 m, final 0.020 m;
  // estimate 0.038 m, 1.77 deg, the error's whole angle); the Table 4-1 loops lose 0.409 m. docs/control.md
  // says why.
  EXPECT_LE(est.tracking_rms_m, 0.10);
  EXPECT_LT(est.tracking_max_m, 0.30);
  EXPECT_LT(est.final_error_m, 0.10);
  EXPECT_LT(est.estimate_position_rmse_m, 0.06);
  EXPECT_LT(est.estimate_position_max_m, 0.15);
  EXPECT_LT(math::rad_to_deg(est.estimate_attitude_rmse_rad), 2.0);  // measured 1.774 (1.03 as the Euler angles' RMS)
  EXPECT_GT(est.tracking_rms_m, truth_flown.tracking_rms_m);  // the estimate's error is flown too
  EXPECT_NEAR(old.tracking_rms_m, 0.409, 0.002);
  EXPECT_NEAR(old.tracking_max_m, 0.938, 0.002);
  EXPECT_LT(est.tracking_rms_m, 0.25 * old.tracking_rms_m);
}

TEST(FlyOnEstimate, TheRobustDefaultFliesAsWellAndSaysOk) {
  // What `quadnav simulate --fly-on estimate` flies out of the box: gates, plausibility range,
  // supervisor, fusion timeout on (measured 0.075 m RMS, max 0.212 m; thesis profile 0.074 m).
  Scenario s = default_scenario();
  s.fly_on = FlyOn::kEstimate;
  ASSERT_EQ(s.estimator.profile, estimation::Profile::kRobust);
  ASSERT_TRUE(s.estimator.gate);
  const FlightSummary sum = fly(s, "");
  EXPECT_LE(sum.tracking_rms_m, 0.10);
  EXPECT_LT(sum.tracking_max_m, 0.30);
  ASSERT_TRUE(sum.estimate_verdict.has_value());
  EXPECT_EQ(sum.estimate_verdict->verdict, estimation::Verdict::kOk) << sum.estimate_verdict->line();
}

TEST(FlyOnEstimate, AllIrDeadHoldsTheVehicleInsteadOfFlyingOnAMadeUpPosition) {
  // All six IR dead for 4 s: the position is flagged invalid (the dead-reckoning limit, its
  // sigma) and the controller holds a level attitude and the hover thrust instead of chasing
  // it; the supervisor never resets to the room's centre. Today's main with gates, range check
  // and supervisor on: the estimate sat at the room centre while the vehicle flew 16 m below the floor.
  Scenario s = default_scenario();
  s.fly_on = FlyOn::kEstimate;
  s.duration_s = 30.0;
  for (int i = 0; i < 6; ++i) {
    sensors::Fault f;
    f.type = sensors::FaultType::kIrDead;
    f.ir_sensor = i;
    f.start_s = 15.0;
    f.duration_s = 4.0;
    s.faults.faults.push_back(f);
  }
  const FlightSummary sum = fly(s, "");
  ASSERT_TRUE(sum.estimate_verdict.has_value());
  EXPECT_NE(sum.estimate_verdict->verdict, estimation::Verdict::kOk);
  bool flagged = false;
  for (const auto& e : sum.estimate_verdict->events) flagged = flagged || e.what == "position_invalid";
  EXPECT_TRUE(flagged) << sum.estimate_verdict->line();
  EXPECT_TRUE(sum.estimate_faults.resets.empty()) << "a reset without ranges would invent a position";
  // Flagged within 3 s of the dropout (the sigma bound or the 2-s dead-reckoning limit), and the
  // flight says it cannot be trusted at its end.
  double first_invalid_s = 1e9;
  for (const auto& e : sum.estimate_verdict->events) {
    if (e.what == "position_invalid") first_invalid_s = std::min(first_invalid_s, e.t_s);
  }
  EXPECT_LT(first_invalid_s, 1.0 + 15.0 + 3.0);  // hold 1 s + fault start 15 s (times from the release)
  EXPECT_EQ(sum.estimate_verdict->verdict, estimation::Verdict::kInvalid) << sum.estimate_verdict->line();
  // Not yet: the level-attitude hold does not stop the velocity the vehicle had when the flag came
  // (measured: it drifts out of the room; docs/reliability.md, "Validity and the verdict").
}

TEST(FlyOnEstimate, HoldKeepsTheVehicleStillAndDelaysTheFlight) {
  const Scenario s = on_estimate(0.5);
  Simulator sim(s, std::make_unique<EstimatorSource>(estimator_source_config(s)));
  ASSERT_EQ(sim.hold_us(), 1'000'000u);
  EXPECT_EQ(sim.end_time_us(), 1'500'000u);
  std::vector<std::uint64_t> ticks;
  SimObservers obs;
  obs.command = [&ticks](const CommandRecord& r) { ticks.push_back(r.time_us); };
  while (sim.time_us() < sim.hold_us()) {
    EXPECT_EQ(sim.truth().position_ned_m, s.initial.position_ned_m);
    sim.step(obs);
  }
  EXPECT_TRUE(ticks.empty());
  EXPECT_EQ(sim.truth().position_ned_m, s.initial.position_ned_m);
  EXPECT_EQ(sim.truth().velocity_body_m_s, Eigen::Vector3d::Zero());
  // The trajectory is the scenario's, delayed by the hold.
  const control::Trajectory plain(s.waypoints, s.trajectory_mode);
  EXPECT_NEAR((sim.trajectory().sample(4.0).position_ned_m - plain.sample(3.0).position_ned_m).norm(), 0.0, 1e-12);
  sim.run(obs);
  ASSERT_FALSE(ticks.empty());
  EXPECT_EQ(ticks.front(), 1'000'000u);
  EXPECT_EQ(ticks.size(), 50u);
  const auto& src = dynamic_cast<const EstimatorSource&>(sim.source());
  EXPECT_TRUE(src.initialised());
  EXPECT_EQ(src.init_samples(), 100);  // the 100 Hz accelerometer over the 1 s hold
}

TEST(FlyOnEstimate, SameSeedSameFilesBitForBit) {
  const fs::path base = fresh_dir("determinism");
  for (const char* run : {"a", "b"}) {
    fs::create_directories(base / run);
    fly(on_estimate(6.0), (base / run).string());
  }
  fs::create_directories(base / "c");
  fly(on_estimate(6.0, 2), (base / "c").string());
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv", "estimate.csv"}) {
    const std::string a = slurp(base / "a" / f);
    EXPECT_GT(a.size(), 1000u) << f;
    EXPECT_EQ(a, slurp(base / "b" / f)) << f;
  }
  EXPECT_NE(slurp(base / "a" / "truth.csv"), slurp(base / "c" / "truth.csv"));
  fs::remove_all(base);
}

TEST(FlyOnEstimate, TheEstimatorBlockDoesNotTouchATruthFlight) {
  Scenario a = default_scenario();
  a.duration_s = 5.0;
  Scenario b = a;
  b.estimator.ir_mask = 0x15;  // X1-Y1-Z1
  b.estimator.gate = true;
  b.estimator.init_window_s = 2.0;
  const fs::path base = fresh_dir("truth_untouched");
  fs::create_directories(base / "a");
  fs::create_directories(base / "b");
  fly(a, (base / "a").string());
  fly(b, (base / "b").string());
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv"}) EXPECT_EQ(slurp(base / "a" / f), slurp(base / "b" / f)) << f;
  EXPECT_FALSE(fs::exists(base / "a" / "estimate.csv"));
  fs::remove_all(base);
}

TEST(FlyOnEstimate, TheOnEstimateLoopsDoNotTouchATruthFlight) {
  Scenario a = default_scenario();
  a.duration_s = 5.0;
  Scenario b = a;
  b.controller_on_estimate.loops.x.kp = -3.0;
  b.controller_on_estimate.loops.velocity_observer.bandwidth_rad_s = 20.0;
  b.controller_on_estimate.loops.disturbance_feedforward = false;
  const fs::path base = fresh_dir("truth_loops_untouched");
  fs::create_directories(base / "a");
  fs::create_directories(base / "b");
  fly(a, (base / "a").string());
  fly(b, (base / "b").string());
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv"}) EXPECT_EQ(slurp(base / "a" / f), slurp(base / "b" / f)) << f;
  fs::remove_all(base);
}

TEST(FlyOnEstimate, OnEstimateLoopsAreFlownAndCanBeSwitchedOff) {
  // The same sensors (seed), different loops: the flights differ from the first controller tick on.
  Scenario a = on_estimate(3.0);
  Scenario b = a;
  b.controller_on_estimate.enabled = false;
  Scenario c = b;
  c.controller_on_estimate.loops.x.kp = -3.0;  // not flown while disabled
  Simulator sa(a, std::make_unique<EstimatorSource>(estimator_source_config(a)));
  Simulator sb(b, std::make_unique<EstimatorSource>(estimator_source_config(b)));
  Simulator sc(c, std::make_unique<EstimatorSource>(estimator_source_config(c)));
  const Trace ta = trace(sa), tb = trace(sb), tc = trace(sc);
  ASSERT_EQ(ta.command.size(), tb.command.size());
  EXPECT_NE(ta.command[1], tb.command[1]);
  ASSERT_EQ(tb.command.size(), tc.command.size());
  for (std::size_t i = 0; i < tb.command.size(); ++i) ASSERT_EQ(tb.command[i], tc.command[i]) << i;
}

TEST(FlyOnEstimate, TemplateFlownOnTheEstimateIsTheBuiltInDefault) {
  // configs/scenario.yaml's controller.on_estimate block holds the design's numbers: flown on the
  // estimate, the template and the built-in default fly the same flight, bit for bit.
  Scenario f = load_scenario(std::string(QUADNAV_SOURCE_DIR) + "/configs/scenario.yaml");
  Scenario b = default_scenario();
  f.fly_on = b.fly_on = FlyOn::kEstimate;
  f.duration_s = b.duration_s = 10.0;
  const fs::path base = fresh_dir("template_on_estimate");
  fs::create_directories(base / "file");
  fs::create_directories(base / "builtin");
  fly(f, (base / "file").string());
  fly(b, (base / "builtin").string());
  for (const char* name : {"truth.csv", "commands.csv", "estimate.csv"}) {
    EXPECT_EQ(slurp(base / "file" / name), slurp(base / "builtin" / name)) << name;
  }
  fs::remove_all(base);
}

TEST(FlyOnEstimate, ControllerNeverReadsTheTruth) {
  // Poison everything true the source is shown (the state; the sample's true biases and walls are
  // not even passed, see EditingSource): the flight is the same, bit for bit.
  const Scenario s = on_estimate(8.0);
  Simulator clean(s, std::make_unique<EstimatorSource>(estimator_source_config(s)));
  Simulator poisoned(s, std::make_unique<EditingSource>(s, [](std::uint64_t, vehicle::VehicleState& t,
                                                              records::SensorSample& m) {
    t.position_ned_m.setConstant(kNaN);
    t.velocity_body_m_s.setConstant(kNaN);
    t.q_ned_body.coeffs().setConstant(kNaN);
    t.rate_body_rad_s.setConstant(kNaN);
    m.line = 12345;  // not read either
  }));
  const Trace a = trace(clean), b = trace(poisoned);
  ASSERT_EQ(a.command.size(), b.command.size());
  ASSERT_EQ(a.command.size(), 800u);
  for (std::size_t i = 0; i < a.command.size(); ++i) ASSERT_EQ(a.command[i], b.command[i]) << "tick " << i;
  EXPECT_EQ(a.position.back(), b.position.back());
  EXPECT_TRUE(a.position.back().allFinite());
}

TEST(FlyOnEstimate, ACorruptedSensorChangesTheFlight) {
  // X1 reads 0.15 m (1.5 sigma) long after the release. A truth-flown flight ignores the sensors;
  // this one flies on the filter, so the real vehicle goes elsewhere. (The filter does not simply
  // shift x by half the offset: the inconsistency between X1 and X2 also leaks into the attitude
  // and accelerometer-bias states, so only the change is asserted, not its direction.)
  const Scenario s = on_estimate(12.0);
  Simulator clean(s, std::make_unique<EstimatorSource>(estimator_source_config(s)));
  Simulator biased(s, std::make_unique<EditingSource>(s, [](std::uint64_t t_us, vehicle::VehicleState&,
                                                            records::SensorSample& m) {
    if (t_us >= 1'000'000u && m.ir_m[0]) *m.ir_m[0] += 0.15;
  }));
  const Trace a = trace(clean), b = trace(biased);
  ASSERT_EQ(a.position.size(), b.position.size());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < a.position.size(); ++i) max_diff = std::max(max_diff, (b.position[i] - a.position[i]).norm());
  for (std::size_t i = 0; i < 1000; ++i) ASSERT_EQ(a.position[i], b.position[i]) << "differs during the hold";
  RecordProperty("max_position_change_m", std::to_string(max_diff));
  std::printf("figure: X1 +0.15 m -> the flown vehicle moves up to %.3f m away from the clean flight\n", max_diff);
  EXPECT_GT(max_diff, 0.05);
}

TEST(FlyOnEstimate, DivergenceStopsTheRunWithWhatAndWhen) {
  const Scenario s = on_estimate(10.0);
  // From t = 4 s the forward and backward sensors claim a wall 30 m away and 0.2 m away: the
  // estimate is dragged out of the room.
  Simulator sim(s, std::make_unique<EditingSource>(s, [](std::uint64_t t_us, vehicle::VehicleState&,
                                                         records::SensorSample& m) {
    if (t_us < 4'000'000u) return;
    if (m.ir_m[0]) *m.ir_m[0] = 30.0;
    if (m.ir_m[1]) *m.ir_m[1] = 0.2;
  }));
  try {
    sim.run();
    FAIL() << "no divergence reported";
  } catch (const EstimatorDiverged& e) {
    EXPECT_GE(e.time_us(), 4'000'000u);
    EXPECT_LT(e.time_us(), 11'000'000u);
    const std::string what = e.what();
    EXPECT_NE(what.find("t = "), std::string::npos) << what;
    EXPECT_TRUE(what.find("left the room") != std::string::npos || what.find("threw") != std::string::npos ||
                what.find("non-finite") != std::string::npos)
        << what;
  }
}

TEST(FlyOnEstimate, FlyWritesEstimateCsvWithTheColumnsOfQuadnavEstimate) {
  const fs::path dir = fresh_dir("files");
  const FlightSummary sum = fly(on_estimate(3.0), dir.string());
  const io::CsvTable est = io::read_csv((dir / "estimate.csv").string());
  EXPECT_EQ(est.rows.size(), sum.estimate_rows);
  EXPECT_TRUE(est.skipped.empty());
  // The same schema as `quadnav estimate --filter full` on this flight's sensors.csv.
  const records::SensorLog log = records::read_sensor_log((dir / "sensors.csv").string());
  const replay::EstimateRun offline = replay::run_estimate(log, replay::EstimateConfig{});
  EXPECT_EQ(est.columns, offline.schema.columns());
  EXPECT_EQ(estimation::full_filter_schema().columns(), offline.schema.columns());
  // Rows start at the release and sigmas are positive.
  const auto t = est.column("t_s");
  ASSERT_TRUE(t.has_value());
  EXPECT_GE(est.rows.front()[*t], 1.0);
  const std::string summary = slurp(dir / "summary.json");
  for (const char* key : {"\"fly_on\": \"estimate\"", "\"estimation\"", "\"position_rmse_m\"", "\"attitude_rmse_rad\""}) {
    EXPECT_NE(summary.find(key), std::string::npos) << key << "\n" << summary;
  }
  fs::remove_all(dir);
}

// The fault handling of `quadnav estimate` runs in the loop too: X1 and Y1 read 9 m (outside the
// 4 m room) for 0.4 s from 5 s after the release; with `imu_gap` the IMU also drops out for 0.2 s
// from 9 s (a gap for the IMU guard).
// Flown with the Table 4-1 loops (controller.on_estimate.enabled: false), the loops the figures of
// docs/reliability.md were measured with: whether the estimate, reset while the 9-m readings go on,
// stays inside the room until they end depends on when the reset falls, not on the vehicle (it
// moves by centimetres); with the estimate loops the reset falls 43 ms earlier and the estimate is
// dragged out again (FlyOnEstimateDesign.SupervisedFaultsEndOnTheEstimateNotTheVehicle).
// `quadnav estimate` on the sensors.csv a flight of `s` wrote in dir, set up as the in-loop filter
// ran (profile, faults, engine; the same init window), written to dir/offline; expects its
// estimate.csv to equal the flight's byte for byte.
replay::EstimateRun estimate_offline_as_in_loop(const Scenario& s, const fs::path& dir) {
  const records::SensorLog log = records::read_sensor_log((dir / "sensors.csv").string());
  replay::EstimateConfig cfg = replay::estimate_config_for(s.estimator.profile);
  cfg.faults = s.estimator.faults;
  cfg.full_tuning.engine = s.estimator.engine;
  // The in-loop filter averages the samples before the release (t < 1 s) and starts at the last.
  const std::uint64_t t0 = log.rows.front().time_us;
  cfg.init_window_s = static_cast<double>(999'999 - t0) * 1e-6;
  replay::EstimateRun offline = replay::run_estimate(log, cfg);
  const fs::path off = dir / "offline";
  fs::create_directories(off);
  replay::write_estimate(offline, off.string());
  EXPECT_EQ(slurp(dir / "estimate.csv"), slurp(off / "estimate.csv"));
  return offline;
}

Scenario with_faults(bool supervisor, bool imu_gap = false) {
  Scenario s = on_estimate(14.0);
  s.controller_on_estimate.enabled = false;
  sensors::Fault ir;
  ir.type = sensors::FaultType::kIrOutOfRange;
  ir.start_s = 5.0;
  ir.duration_s = 0.4;
  ir.value_m = 9.0;
  ir.ir_sensor = 0;  // X1
  s.faults.faults.push_back(ir);
  ir.ir_sensor = 2;  // Y1
  s.faults.faults.push_back(ir);
  s.estimator.faults.supervisor.enabled = supervisor;
  if (!imu_gap) return s;
  sensors::Fault drop;
  drop.type = sensors::FaultType::kImuDrop;
  drop.start_s = 9.0;
  drop.duration_s = 0.2;
  drop.probability = 1.0;
  s.faults.faults.push_back(drop);
  return s;
}

// One step function (estimation::FullStepper) for both: the in-loop estimate.csv equals
// `quadnav estimate` on the flight's own sensors.csv, byte for byte, resets included.
// With `plausible_only` the IR plausibility range refuses the faulty readings instead, so there is
// no reset: the UKF, reset at 7.29 s while the 9-m readings go on, is pulled out of the room again
// inside the supervisor's quiet interval and the flight stops at 7.40 s (docs/reliability.md).
void expect_in_loop_equals_offline(estimation::FilterEngine engine, bool plausible_only) {
  Scenario s = with_faults(true, true);
  s.estimator.engine = engine;
  if (plausible_only) s.estimator.faults.ir_max_m = 5.5;
  const fs::path dir = fresh_dir(engine == estimation::FilterEngine::kEkf ? "same_step" : "same_step_ukf");
  const FlightSummary sum = fly(s, dir.string());
  if (plausible_only) {
    EXPECT_TRUE(sum.estimate_faults.resets.empty());
    EXPECT_GT(sum.estimate_faults.ir_out_of_range, 20u);  // X1 and Y1 for 0.4 s
  } else {
    ASSERT_FALSE(sum.estimate_faults.resets.empty()) << "the supervisor never acted: the test would prove little";
  }
  EXPECT_EQ(sum.estimate_faults.imu.gaps, 1u);
  EXPECT_NEAR(sum.estimate_faults.imu.max_gap_s, 0.2, 0.011);
  const replay::EstimateRun offline = estimate_offline_as_in_loop(s, dir);
  ASSERT_EQ(offline.summary.faults.resets.size(), sum.estimate_faults.resets.size());
  for (std::size_t i = 0; i < sum.estimate_faults.resets.size(); ++i) {
    EXPECT_EQ(offline.summary.faults.resets[i].t_s, sum.estimate_faults.resets[i].t_s);
    EXPECT_EQ(offline.summary.faults.resets[i].reason, sum.estimate_faults.resets[i].reason);
  }
  EXPECT_EQ(offline.summary.faults.imu.gaps, sum.estimate_faults.imu.gaps);
  const std::string summary = slurp(dir / "summary.json");
  EXPECT_NE(summary.find("\"reset_count\": " + std::to_string(sum.estimate_faults.resets.size())), std::string::npos)
      << summary;
  fs::remove_all(dir);
}

TEST(FlyOnEstimate, InLoopFilterStepsAsQuadnavEstimateBitForBit) {
  expect_in_loop_equals_offline(estimation::FilterEngine::kEkf, false);
}

TEST(FlyOnEstimate, UnscentedInLoopFilterStepsAsQuadnavEstimateBitForBit) {
  expect_in_loop_equals_offline(estimation::FilterEngine::kUkf, true);
}

TEST(FlyOnEstimate, InLoopFilterUnderTheEstimateLoopsStepsAsQuadnavEstimateBitForBit) {
  // The loops do not change the filter: on a clean flight flown with the estimate loops the in-loop
  // estimate.csv is `quadnav estimate` on the flight's sensors.csv, byte for byte.
  const Scenario s = on_estimate(14.0);
  ASSERT_TRUE(s.controller_on_estimate.enabled);
  const fs::path dir = fresh_dir("same_step_estimate_loops");
  (void)fly(s, dir.string());
  (void)estimate_offline_as_in_loop(s, dir);
  fs::remove_all(dir);
}

TEST(FlyOnEstimate, SupervisorKeepsTheFlightGoingWhereTheUnsupervisedRunStops) {
  // Without the supervisor the out-of-room ranges drag the estimate out and the run stops.
  try {
    (void)fly(with_faults(false), "");
    FAIL() << "the unsupervised run did not stop";
  } catch (const EstimatorDiverged& e) {
    EXPECT_GE(e.time_us(), 6'000'000u);  // the fault starts 5 s after the 1-s release
    EXPECT_LT(e.time_us(), 7'000'000u);
  }
  // With it the filter is reset from the measurements, the flight completes, and the estimate is
  // back to its fault-free accuracy after the last reset.
  const Scenario s = with_faults(true);
  Simulator sim(s, std::make_unique<EstimatorSource>(estimator_source_config(s)));
  const auto& src = dynamic_cast<const EstimatorSource&>(sim.source());
  double worst_late_m = 0.0;
  SimObservers obs;
  std::uint64_t last_reset_us = 0;
  obs.sensors = [&](const sensors::SimulatedSample&) {
    const auto f = src.faults();
    if (!f.resets.empty()) last_reset_us = static_cast<std::uint64_t>(std::llround(f.resets.back().t_s * 1e6));
    if (!src.initialised() || last_reset_us == 0 || sim.time_us() < last_reset_us + 3'000'000u) return;
    const Eigen::Vector3d p = src.filter().state().segment<3>(estimation::kNavX);
    worst_late_m = std::max(worst_late_m, (p - sim.truth().position_ned_m).norm());
  };
  sim.run(obs);
  EXPECT_GE(sim.time_us(), sim.end_time_us());
  const auto f = src.faults();
  ASSERT_FALSE(f.resets.empty());
  EXPECT_EQ(f.resets.front().reason, "position_outside_room");
  EXPECT_GT(last_reset_us, 6'000'000u);
  std::printf("figure: supervised in-loop run: %zu resets (last at %.3f s); position error 3 s after it <= %.3f m\n",
              f.resets.size(), static_cast<double>(last_reset_us) * 1e-6, worst_late_m);
  EXPECT_LT(worst_late_m, 0.15);
}

TEST(FlyOnEstimate, IrPlausibilityRangeRejectsTheOutOfRoomReadings) {
  Scenario s = with_faults(false);
  s.estimator.faults.ir_max_m = 5.5;  // the Sharp sensors' union range (table 7-2)
  const FlightSummary sum = fly(s, "");
  EXPECT_GT(sum.estimate_faults.ir_out_of_range, 10u);
  EXPECT_TRUE(sum.estimate_faults.resets.empty());
  EXPECT_LT(sum.estimate_position_max_m, 0.2);
}

// ---- scenario keys ---------------------------------------------------------------------------

const char* kMinimal =
    "duration_s: 2.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n";

TEST(FlyOnEstimateScenario, KeysAreRead) {
  const Scenario d = load_scenario_string(kMinimal, "min.yaml");
  EXPECT_EQ(d.fly_on, FlyOn::kTruth);
  EXPECT_EQ(d.estimator.ir_mask, estimation::kAllIr);
  EXPECT_TRUE(d.estimator.gate);  // the robust profile, the default
  EXPECT_EQ(d.estimator.profile, estimation::Profile::kRobust);
  EXPECT_EQ(d.estimator.init_window_s, 1.0);
  const Scenario s = load_scenario_string(std::string(kMinimal) +
                                              "fly_on: estimate\n"
                                              "estimator:\n"
                                              "  ir: X1,y1-Z1\n"
                                              "  profile: thesis\n"
                                              "  gate: true\n"
                                              "  init_window_s: 0.5\n",
                                          "est.yaml");
  EXPECT_EQ(s.fly_on, FlyOn::kEstimate);
  EXPECT_EQ(s.estimator.ir_mask, estimation::parse_ir_mask("X1-Y1-Z1"));
  EXPECT_TRUE(s.estimator.gate);
  EXPECT_EQ(s.estimator.init_window_s, 0.5);
  const EstimatorSourceConfig c = estimator_source_config(s);
  EXPECT_EQ(c.init_window_us, 500'000u);
  EXPECT_TRUE(c.tuning.mag_gate.enabled);
  EXPECT_TRUE(c.tuning.ir_gates[5].enabled);
  EXPECT_FALSE(c.faults.supervisor.enabled);  // the thesis profile, with the gate set again after it
  EXPECT_FALSE(std::isfinite(c.faults.fusion_timeout_s));
  EXPECT_DOUBLE_EQ(c.tuning.imu_guard.nominal_period_s, 0.01);  // the gyro's 100 Hz
  EXPECT_TRUE(d.controller_on_estimate.enabled);
  EXPECT_EQ(d.controller_on_estimate.loops.velocity_observer.bandwidth_rad_s, 6.0);
  const Scenario l = load_scenario_string(std::string(kMinimal) +
                                              "controller:\n"
                                              "  tilt_limit_deg: 15\n"
                                              "  on_estimate:\n"
                                              "    enabled: false\n"
                                              "    x: {kp: -0.5, kd: -0.3}\n"
                                              "    pitch: {kp: 1.5, ki: 0.5, kd: 0.45, integral_band: .inf}\n"
                                              "    velocity_observer: {bandwidth_rad_s: 4.5}\n"
                                              "    acceleration_feedforward: false\n"
                                              "    disturbance_feedforward: false\n",
                                          "loops.yaml");
  const EstimateControllerOptions& e = l.controller_on_estimate;
  EXPECT_FALSE(e.enabled);
  EXPECT_EQ(e.loops.x.kp, -0.5);
  EXPECT_EQ(e.loops.x.kd, -0.3);
  EXPECT_EQ(e.loops.x.ki, 0.0);
  EXPECT_EQ(e.loops.y.kp, control::EstimateLoops{}.y.kp);  // untouched keys keep the design
  EXPECT_EQ(e.loops.pitch.kd, 0.45);
  EXPECT_TRUE(std::isinf(e.loops.pitch.integral_band));
  EXPECT_EQ(e.loops.velocity_observer.bandwidth_rad_s, 4.5);
  EXPECT_FALSE(e.loops.acceleration_feedforward);
  EXPECT_FALSE(e.loops.disturbance_feedforward);
  const control::ControllerParams flown = control::with_loops(l.controller, e.loops);
  EXPECT_EQ(flown.x.output_max, math::deg_to_rad(15.0));  // the shared tilt limit
  const Scenario f = load_scenario_string(std::string(kMinimal) +
                                              "estimator:\n"
                                              "  faults: {ir_max_m: 5.5, supervisor: {enabled: true, room_margin_m: 0.3}}\n"
                                              "  imu_guard: {gap_periods: 3, clipped_acc_var: 9}\n",
                                          "faults.yaml");
  EXPECT_EQ(f.estimator.faults.ir_max_m, 5.5);
  EXPECT_TRUE(f.estimator.faults.supervisor.enabled);
  EXPECT_EQ(f.estimator.faults.supervisor.room_margin_m, 0.3);
  EXPECT_EQ(f.estimator.imu_guard.gap_periods, 3.0);
  const EstimatorSourceConfig fc = estimator_source_config(f);
  EXPECT_EQ(fc.tuning.imu_guard.clipped_acc_var, 9.0);
  EXPECT_TRUE(fc.faults.supervisor.enabled);
}

struct BadKey {
  const char* name;
  std::string yaml;
  std::string key;
  int line;
};
// gtest prints the case by its name (not as raw bytes) in failure messages.
void PrintTo(const BadKey& c, std::ostream* os) { *os << c.name; }

class FlyOnEstimateBadKey : public ::testing::TestWithParam<BadKey> {};

TEST_P(FlyOnEstimateBadKey, NamesFileKeyAndLine) {
  const BadKey& c = GetParam();
  try {
    (void)load_scenario_string(std::string(kMinimal) + c.yaml, "bad.yaml");
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_EQ(e.line(), static_cast<std::size_t>(c.line)) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FlyOnEstimateBadKey,
    ::testing::Values(BadKey{"fly_on_value", "fly_on: sideways\n", "fly_on", 5},
                      BadKey{"fly_on_type", "fly_on: [truth]\n", "fly_on", 5},
                      BadKey{"unknown_ir", "estimator:\n  ir: X1-Q7\n", "estimator.ir", 6},
                      BadKey{"ir_list", "estimator:\n  ir: [X1, Y1]\n", "estimator.ir", 6},
                      BadKey{"empty_ir", "estimator:\n  ir: ''\n", "estimator.ir", 6},
                      BadKey{"gate_type", "estimator:\n  gate: maybe\n", "estimator.gate", 6},
                      BadKey{"window_zero", "estimator:\n  init_window_s: 0\n", "estimator.init_window_s", 6},
                      BadKey{"window_nan", "estimator:\n  init_window_s: .nan\n", "estimator.init_window_s", 6},
                      BadKey{"unknown_key", "estimator:\n  gates: true\n", "estimator.gates", 6},
                      BadKey{"ir_max_below_min", "estimator:\n  faults:\n    ir_min_m: 2\n    ir_max_m: 1\n",
                             "estimator.faults.ir_max_m", 8},
                      BadKey{"supervisor_key", "estimator:\n  faults:\n    supervisor: {enable: true}\n",
                             "estimator.faults.supervisor.enable", 7},
                      BadKey{"guard_type", "estimator:\n  imu_guard:\n    enabled: often\n", "estimator.imu_guard.enabled", 7},
                      BadKey{"loops_key", "controller:\n  on_estimate:\n    x: {kp: 1, kdd: 2}\n",
                             "controller.on_estimate.x.kdd", 7},
                      BadKey{"loops_enabled", "controller:\n  on_estimate:\n    enabled: sometimes\n",
                             "controller.on_estimate.enabled", 7},
                      BadKey{"loops_gain_nan", "controller:\n  on_estimate:\n    roll: {kd: .nan}\n",
                             "controller.on_estimate.roll.kd", 7},
                      BadKey{"observer_negative", "controller:\n  on_estimate:\n    velocity_observer: {bandwidth_rad_s: -1}\n",
                             "controller.on_estimate.velocity_observer.bandwidth_rad_s", 7},
                      BadKey{"observer_key", "controller:\n  on_estimate:\n    velocity_observer: {thrust_lag_s: 0.08}\n",
                             "controller.on_estimate.velocity_observer.thrust_lag_s", 7},
                      BadKey{"feedforward_type", "controller:\n  on_estimate:\n    disturbance_feedforward: 2\n",
                             "controller.on_estimate.disturbance_feedforward", 7}),
    [](const ::testing::TestParamInfo<BadKey>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace quadnav::sim
