// The fault matrix (issue 14 item 4): every injected fault type of the scenario (configs/scenario.yaml,
// docs/reliability.md "Faults") x the AHRS, the full EKF and the full UKF x offline (`quadnav
// estimate` of a simulated log: replay::resolve_setup + replay::run_estimate, as the command runs
// it) and in the loop (`--fly-on estimate`: sim::Simulator with sim::EstimatorSource), all on the
// robust default profile. The AHRS is offline only: `--fly-on estimate` flies the full filter
// (there is no position without it).
//
// The criterion (docs/reliability.md, "Fault matrix"), per state group g the filter vouches for
// (position, velocity, attitude; the AHRS: attitude) and every estimate row scored against the truth:
//
//   error   position: |p - p_true| (3-D); velocity: |V - V_true| (body frame, the state);
//           attitude: the largest of the three wrapped Euler-angle errors (the validity rule's
//           sigma is the largest angle's too)
//   bound   B_g = 2 x the validity sigma bound of estimation/validity.hpp: 1 m, 2 m/s, 20 deg
//   rule    a row whose group g is flagged valid with an error above B_g is silently wrong unless
//           the error has been above B_g for at most L = 0.5 s (the latency allowed for the flag to
//           come): an excursion beyond the bound must be flagged invalid within L and stay
//           flagged while it lasts.
//
// Every case passes by one of the two ways, a bounded error or an invalid flag in time; the table
// of the doc is what the test prints (QUADNAV_FAULT_MATRIX_TABLE=PATH writes it to PATH):
//   QUADNAV_FAULT_MATRIX_TABLE=out/fault-matrix.md build/tests/integration/integration_test --gtest_filter='Faults/FaultMatrix.*'

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/estimation/ahrs_model.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/estimation/validity.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/replay/setup.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav {
namespace {

// A short flight: the default flight's take-off and the start of its first leg, the fault from 4 s
// to 7 s after the release (the IMU drop 0.3 s, as the template's), 4 s after it.
constexpr double kFlight_s = 11.0;
constexpr double kFaultStart_s = 4.0;
constexpr double kFaultDuration_s = 3.0;
constexpr double kLatency_s = 0.5;    // L: the flag may come this long after the error passes B_g
constexpr double kBoundFactor = 2.0;  // B_g = kBoundFactor x the validity sigma bound

enum Group { kPosition, kVelocity, kAttitude, kGroupCount };
constexpr const char* kGroupNames[kGroupCount] = {"position", "velocity", "attitude"};
constexpr const char* kGroupUnits[kGroupCount] = {"m", "m/s", "deg"};

double bound(Group g) {
  const estimation::ValidityConfig v;
  const double sigma[kGroupCount] = {v.max_position_sigma_m, v.max_velocity_sigma_m_s, v.max_attitude_sigma_rad};
  return kBoundFactor * sigma[g];
}
// In the unit the table shows.
double shown(Group g, double value) { return g == kAttitude ? math::rad_to_deg(value) : value; }

enum class Filter { kAhrs, kEkf, kUkf };
enum class Mode { kOffline, kInLoop };
const char* filter_name(Filter f) { return f == Filter::kAhrs ? "ahrs" : f == Filter::kEkf ? "ekf" : "ukf"; }
const char* mode_name(Mode m) { return m == Mode::kOffline ? "offline" : "in_loop"; }

struct FaultCase {
  std::string name;  // the test's name (identifier characters)
  std::string what;  // the table's row
  std::vector<std::string> entries;  // the scenario's `faults:` list, in its own words
  // The hard case (all six IR dead): the position must be flagged invalid before its error passes
  // the bound, not only within the latency after.
  bool position_flagged_first{false};
};

// One entry of `faults:` on the fault window.
std::string entry(const std::string& what, double duration_s = kFaultDuration_s) {
  return "{" + what + ", start_s: " + std::to_string(kFaultStart_s) + ", duration_s: " + std::to_string(duration_s) + "}";
}

// The template's example of each type (configs/scenario.yaml, `faults:`), on the short flight's window.
const std::vector<FaultCase>& fault_cases() {
  static const std::vector<FaultCase> cases = [] {
    std::vector<FaultCase> c;
    c.push_back({"none", "none (reference)", {}});
    c.push_back({"ir_dead_x1", "`ir_dead` X1", {entry("type: ir_dead, sensor: X1")}});
    FaultCase all{"ir_dead_all", "`ir_dead` all six IR", {}, true};
    for (const char* sensor : {"X1", "X2", "Y1", "Y2", "Z1", "Z2"}) {
      all.entries.push_back(entry(std::string("type: ir_dead, sensor: ") + sensor));
    }
    c.push_back(all);
    c.push_back({"ir_stuck_z1", "`ir_stuck` Z1 at 0.6 m", {entry("type: ir_stuck, sensor: Z1, value_m: 0.6")}});
    c.push_back({"ir_spikes_y1", "`ir_spikes` Y1, p 0.3, +-1 m",
                 {entry("type: ir_spikes, sensor: Y1, probability: 0.3, size_m: 1.0")}});
    c.push_back({"ir_out_of_range_x2", "`ir_out_of_range` X2 at 9 m",
                 {entry("type: ir_out_of_range, sensor: X2, value_m: 9.0")}});
    c.push_back({"mag_throttle", "`mag_throttle` [0, 0.8, 0]", {entry("type: mag_throttle, field_body: [0.0, 0.8, 0.0]")}});
    c.push_back({"mag_magnet", "`mag_magnet` [0.4, 0, 0.2]", {entry("type: mag_magnet, field_body: [0.4, 0.0, 0.2]")}});
    c.push_back({"gyro_saturation", "`gyro_saturation` at 3 deg/s", {entry("type: gyro_saturation, limit_deg_s: 3.0")}});
    c.push_back({"acc_clipping", "`acc_clipping` at 0.95 g", {entry("type: acc_clipping, limit_g: 0.95")}});
    c.push_back({"imu_drop", "`imu_drop` p 1 for 0.3 s", {entry("type: imu_drop, probability: 1.0", 0.3)}});
    c.push_back({"time_jump", "`time_jump` +0.5 s", {entry("type: time_jump, jump_s: 0.5")}});
    return c;
  }();
  return cases;
}

// The faults of a case, read as a scenario file's (sim::load_scenario_string).
std::vector<sensors::Fault> faults_of(const FaultCase& c) {
  std::string yaml = "duration_s: 1.0\ntrajectory:\n  waypoints:\n    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\nfaults:";
  if (c.entries.empty()) yaml += " []";
  for (const std::string& e : c.entries) yaml += "\n  - " + e;
  return sim::load_scenario_string(yaml + "\n", "fault_matrix_" + c.name).faults.faults;
}

sim::Scenario short_flight(const FaultCase& c) {
  sim::Scenario s = sim::default_scenario();  // the robust profile in the loop, by default
  s.duration_s = kFlight_s;
  s.seed = 7;
  s.faults.faults = faults_of(c);
  return s;
}

// One scored estimate row: its time from the release, per group its error (NaN: the filter has
// no such group) and its flag.
struct Scored {
  double t_s{0.0};
  std::array<double, kGroupCount> error{};
  std::array<bool, kGroupCount> valid{};
};

struct Truth {
  Eigen::Vector3d position_ned_m, velocity_body_m_s, euler_rad;
};

// A row of estimate.csv (either filter's schema) against the truth at its time.
Scored score(const records::EstimateSchema& schema, const std::vector<double>& cells, double t_s, const Truth& truth) {
  const bool full = schema.validity.size() > 1;
  const std::size_t phi = 1 + static_cast<std::size_t>(full ? int{estimation::kNavPhi} : int{estimation::kAhrsPhi});
  const auto vec = [&cells](std::size_t first) { return Eigen::Vector3d(cells[first], cells[first + 1], cells[first + 2]); };
  Scored s;
  s.t_s = t_s;
  s.error.fill(std::nan(""));
  s.valid.fill(false);
  if (full) {
    s.error[kPosition] = (vec(1 + estimation::kNavX) - truth.position_ned_m).norm();
    s.error[kVelocity] = (vec(1 + estimation::kNavU) - truth.velocity_body_m_s).norm();
  }
  double att = 0.0;
  for (int a = 0; a < 3; ++a) att = std::max(att, std::abs(math::wrap_pi(cells[phi + static_cast<std::size_t>(a)] - truth.euler_rad(a))));
  s.error[kAttitude] = att;
  for (std::size_t g = 0; g < schema.validity.size(); ++g) {
    for (int k = 0; k < kGroupCount; ++k) {
      if (schema.validity[g] == kGroupNames[k]) s.valid[static_cast<std::size_t>(k)] = cells[schema.validity_offset() + g] == 1.0;
    }
  }
  return s;
}

struct ScoredRun {
  std::vector<Scored> rows;
  std::string stopped;  // in the loop: why the flight was stopped (sim::EstimatorDiverged), if it was
  estimation::FaultSummary faults;  // what the fault handling did
};

// ---- offline: `quadnav estimate` on the flight's logs ------------------------------------------

const sim::FlightLog& offline_flight(const FaultCase& c) {
  static std::map<std::string, sim::FlightLog> flights;  // one flight for the three filters
  auto it = flights.find(c.name);
  if (it == flights.end()) it = flights.emplace(c.name, sim::fly_in_memory(short_flight(c))).first;
  return it->second;
}

ScoredRun run_offline(const FaultCase& c, Filter filter, std::optional<double> mag_fusion_timeout_s = std::nullopt) {
  const sim::FlightLog& flight = offline_flight(c);
  replay::EstimateConfig cfg;  // `quadnav estimate`'s defaults: the robust profile
  if (mag_fusion_timeout_s) cfg.faults.mag_fusion_timeout_s = *mag_fusion_timeout_s;
  cfg.filter = filter == Filter::kAhrs ? replay::FilterKind::kAhrs : replay::FilterKind::kFull;
  if (filter == Filter::kUkf) cfg.full_tuning.engine = estimation::FilterEngine::kUkf;
  (void)replay::resolve_setup(cfg, &flight.metadata, &flight.sensors, replay::IrRequest{}, false);
  const replay::EstimateRun est = replay::run_estimate(flight.sensors, cfg, &flight.truth);
  ScoredRun run;
  run.faults = est.summary.faults;
  for (const auto& row : est.rows) {
    const records::ReferenceRow* ref = flight.truth.at(math::to_microseconds(row[0]));
    if (ref == nullptr) continue;
    // The in-memory flight has no hold: its times are times since the release.
    run.rows.push_back(score(est.schema, row, row[0], {*ref->position_ned_m, *ref->velocity_body_m_s, *ref->euler_rad}));
  }
  return run;
}

// ---- in the loop: `quadnav simulate --fly-on estimate` ------------------------------------------

ScoredRun run_in_loop(const FaultCase& c, Filter filter) {
  sim::Scenario s = short_flight(c);
  s.fly_on = sim::FlyOn::kEstimate;
  s.estimator.engine = filter == Filter::kUkf ? estimation::FilterEngine::kUkf : estimation::FilterEngine::kEkf;
  auto source = std::make_unique<sim::EstimatorSource>(sim::estimator_source_config(s));
  sim::EstimatorSource& est = *source;
  sim::Simulator sim(s, std::move(source));
  ScoredRun run;
  // Each filter step against the truth at its time (the simulator moves the truth after the
  // source has observed the step's samples).
  est.set_step_observer([&](const sim::EstimatorStep& step) {
    if (step.row == nullptr) return;
    const vehicle::VehicleState& x = sim.truth();
    const double t_s = math::to_seconds(step.time_us - sim.hold_us());
    run.rows.push_back(score(step.row->schema(), step.row->cells(), t_s,
                             {x.position_ned_m, x.velocity_body_m_s, vehicle::euler_rad(x)}));
  });
  try {
    sim.run();
  } catch (const sim::EstimatorDiverged& e) {
    run.stopped = e.what();  // the flight stops rather than fly on garbage: not silent
  }
  run.faults = est.faults();
  return run;
}

// ---- the criterion --------------------------------------------------------------------------

struct GroupResult {
  bool present{false};
  std::size_t rows{0}, valid_rows{0};
  double max_valid_error{0.0};  // over the rows flagged valid
  double max_error{0.0};        // over every row
  std::optional<double> first_over_s;     // the error first beyond B_g
  std::optional<double> first_invalid_s;  // the first row flagged invalid at or after the fault's start
  bool invalid_before_fault{false};
  // The silently wrong rows: valid, error beyond B_g for longer than L.
  std::size_t silent_rows{0};
  std::optional<Scored> first_silent;
  double first_silent_over_for_s{0.0};
};

struct CaseResult {
  std::array<GroupResult, kGroupCount> groups;
  std::string stopped;
  std::size_t rows_in_fault{0};
};

CaseResult evaluate(const ScoredRun& run) {
  CaseResult r;
  r.stopped = run.stopped;
  for (int k = 0; k < kGroupCount; ++k) {
    const auto g = static_cast<Group>(k);
    GroupResult& out = r.groups[static_cast<std::size_t>(k)];
    const double b = bound(g);
    std::optional<double> over_since;  // start of the current excursion beyond the bound
    for (const Scored& row : run.rows) {
      const double e = row.error[static_cast<std::size_t>(k)];
      if (std::isnan(e)) continue;
      out.present = true;
      ++out.rows;
      out.max_error = std::max(out.max_error, e);
      const bool valid = row.valid[static_cast<std::size_t>(k)];
      if (!valid && row.t_s < kFaultStart_s) out.invalid_before_fault = true;
      if (!valid && row.t_s >= kFaultStart_s && !out.first_invalid_s) out.first_invalid_s = row.t_s;
      if (e > b) {
        if (!over_since) over_since = row.t_s;
        if (!out.first_over_s) out.first_over_s = row.t_s;
      } else {
        over_since.reset();
      }
      if (!valid) continue;
      ++out.valid_rows;
      out.max_valid_error = std::max(out.max_valid_error, e);
      if (over_since && row.t_s - *over_since > kLatency_s) {
        if (out.silent_rows++ == 0) {
          out.first_silent = row;
          out.first_silent_over_for_s = row.t_s - *over_since;
        }
      }
    }
  }
  for (const Scored& row : run.rows) r.rows_in_fault += row.t_s >= kFaultStart_s && row.t_s < kFaultStart_s + kFaultDuration_s;
  return r;
}

// ---- the table ------------------------------------------------------------------------------

using Key = std::tuple<std::size_t, Filter, Mode>;  // fault case, filter, mode
std::map<Key, CaseResult>& results() {
  static std::map<Key, CaseResult> r;
  return r;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
// A time after the fault's start.
std::string after_start(double t_s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.2f s", t_s - kFaultStart_s);
  return buf;
}

// One cell: the largest valid-row error of each group; the groups flagged invalid and when (s
// after the fault's start: the first invalid row from then on); when the error passed its bound, if
// it did; and any silently wrong group.
std::string cell(const CaseResult& r) {
  std::string errors, invalid, over, silent;
  const auto add = [](std::string& list, const std::string& item) { list += (list.empty() ? "" : ", ") + item; };
  for (int k = 0; k < kGroupCount; ++k) {
    const GroupResult& g = r.groups[static_cast<std::size_t>(k)];
    if (!g.present) continue;
    const auto gk = static_cast<Group>(k);
    const std::string letter(1, kGroupNames[k][0]);
    add(errors, fixed(shown(gk, g.max_valid_error), gk == kAttitude ? 1 : 2) + " " + kGroupUnits[k]);
    if (g.first_invalid_s) add(invalid, letter + " " + after_start(*g.first_invalid_s));
    if (g.first_over_s) add(over, letter + " " + after_start(*g.first_over_s));
    if (g.silent_rows > 0) add(silent, letter);
  }
  std::string c = errors + "<br>" + (invalid.empty() ? "never invalid" : "invalid " + invalid);
  if (!over.empty()) c += "<br>over the bound " + over;
  if (!silent.empty()) c += "<br>**silently wrong: " + silent + "**";
  if (!r.stopped.empty()) c += "<br>flight stopped";
  return c;
}

std::string table() {
  const std::vector<std::pair<Filter, Mode>> columns = {{Filter::kAhrs, Mode::kOffline},
                                                        {Filter::kEkf, Mode::kOffline},
                                                        {Filter::kEkf, Mode::kInLoop},
                                                        {Filter::kUkf, Mode::kOffline},
                                                        {Filter::kUkf, Mode::kInLoop}};
  std::string t = "| fault | AHRS offline | EKF offline | EKF in the loop | UKF offline | UKF in the loop |\n";
  t += "| --- | --- | --- | --- | --- | --- |\n";
  for (std::size_t i = 0; i < fault_cases().size(); ++i) {
    std::string line = "| " + fault_cases()[i].what;
    bool any = false;
    for (const auto& [f, m] : columns) {
      const auto it = results().find({i, f, m});
      line += " | " + (it == results().end() ? std::string("—") : cell(it->second));
      any = any || it != results().end();
    }
    if (any) t += line + " |\n";
  }
  return t;
}

struct Param {
  std::size_t fault;
  Filter filter;
  Mode mode;
};
// gtest prints the case by its name (not as raw bytes) in failure messages.
void PrintTo(const Param& p, std::ostream* os) {
  *os << fault_cases()[p.fault].name << " " << filter_name(p.filter) << " " << mode_name(p.mode);
}

class FaultMatrix : public ::testing::TestWithParam<Param> {
 public:
  // After the last case of the process: the table of the cases it ran (all of them with
  // --gtest_filter='Faults/FaultMatrix.*'; one under ctest, which runs each case on its own).
  static void TearDownTestSuite() {
    if (results().empty()) return;
    const std::string t = table();
    std::printf("fault matrix (error bounds %.2f m / %.2f m/s / %.1f deg, latency %.2f s):\n%s", bound(kPosition),
                bound(kVelocity), shown(kAttitude, bound(kAttitude)), kLatency_s, t.c_str());
    if (const char* path = std::getenv("QUADNAV_FAULT_MATRIX_TABLE"); path != nullptr && *path != '\0') {
      const std::filesystem::path out(path);
      if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
      std::ofstream(out) << t;
    }
  }
};

TEST_P(FaultMatrix, ValidRowsAreBoundedOrFlaggedInTime) {
  const Param& p = GetParam();
  const FaultCase& c = fault_cases()[p.fault];
  const ScoredRun run = p.mode == Mode::kOffline ? run_offline(c, p.filter) : run_in_loop(c, p.filter);
  const CaseResult r = evaluate(run);
  results()[{p.fault, p.filter, p.mode}] = r;
  std::string line = cell(r);
  for (std::size_t at = line.find("<br>"); at != std::string::npos; at = line.find("<br>", at)) line.replace(at, 4, "; ");
  std::printf("[%s %s %s] %s\n", c.name.c_str(), filter_name(p.filter), mode_name(p.mode), line.c_str());
  if (!r.stopped.empty()) std::printf("  %s\n", r.stopped.c_str());
  // Not a vacuous pass: the fault window was estimated (a stopped flight is scored up to its stop).
  EXPECT_GT(r.rows_in_fault, 100u);
  if (c.position_flagged_first && p.filter != Filter::kAhrs) {
    const GroupResult& g = r.groups[kPosition];
    ASSERT_TRUE(g.first_invalid_s.has_value()) << "the position was never flagged invalid";
    if (g.first_over_s) {
      EXPECT_LE(*g.first_invalid_s, *g.first_over_s) << "flagged after its error passed the bound";
    }
  }
  // The magnetometer's fusion timeout outlasts the 3-s disturbed field: the gate's rejections of it
  // never reset the heading to the disturbed field.
  if (c.name == "mag_magnet" || c.name == "mag_throttle") {
    EXPECT_EQ(run.faults.mag_fusion_timeout_resets, 0u);
  }
  for (int k = 0; k < kGroupCount; ++k) {
    const GroupResult& g = r.groups[static_cast<std::size_t>(k)];
    if (!g.present) continue;
    const auto gk = static_cast<Group>(k);
    EXPECT_EQ(g.silent_rows, 0u) << kGroupNames[k] << ": " << g.silent_rows << " rows flagged valid with an error above "
                                 << shown(gk, bound(gk)) << " " << kGroupUnits[k] << " for longer than " << kLatency_s
                                 << " s; the first at t = " << g.first_silent->t_s << " s (error "
                                 << shown(gk, g.first_silent->error[static_cast<std::size_t>(k)]) << " "
                                 << kGroupUnits[k] << ", above the bound for " << g.first_silent_over_for_s << " s)";
  }
}

// The magnetometer's fusion timeout against the disturbance the gate is there for, at its longest:
// a magnet five times the matrix's, every reading of whose 3 s the gate rejects (with a 2.5-s
// timeout it fires: not a vacuous pass). With the default the heading is never reset to the
// disturbed field, and the case meets the matrix's criterion.
TEST(FaultMatrixMagTimeout, DoesNotFireInsideAFullyRejected3sDisturbance) {
  const FaultCase c{"mag_magnet_strong", "", {entry("type: mag_magnet, field_body: [2.0, 0.0, 1.0]")}};
  for (const Filter f : {Filter::kAhrs, Filter::kEkf, Filter::kUkf}) {
    EXPECT_GE(run_offline(c, f, 2.5).faults.mag_fusion_timeout_resets, 1u) << filter_name(f);
    const ScoredRun run = run_offline(c, f);
    EXPECT_EQ(run.faults.mag_fusion_timeout_resets, 0u) << filter_name(f);
    const CaseResult r = evaluate(run);
    for (int k = 0; k < kGroupCount; ++k) {
      EXPECT_EQ(r.groups[static_cast<std::size_t>(k)].silent_rows, 0u) << filter_name(f) << " " << kGroupNames[k];
    }
  }
}

std::vector<Param> params() {
  std::vector<Param> p;
  for (std::size_t i = 0; i < fault_cases().size(); ++i) {
    p.push_back({i, Filter::kAhrs, Mode::kOffline});  // the AHRS flies nothing: offline only
    for (const Filter f : {Filter::kEkf, Filter::kUkf}) {
      for (const Mode m : {Mode::kOffline, Mode::kInLoop}) p.push_back({i, f, m});
    }
  }
  return p;
}

INSTANTIATE_TEST_SUITE_P(Faults, FaultMatrix, ::testing::ValuesIn(params()), [](const ::testing::TestParamInfo<Param>& i) {
  return fault_cases()[i.param.fault].name + "_" + filter_name(i.param.filter) + "_" + mode_name(i.param.mode);
});

}  // namespace
}  // namespace quadnav
