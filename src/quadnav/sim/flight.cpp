#include "quadnav/sim/flight.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/estimate_csv.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {

records::ReferenceRow truth_row(std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth& t) {
  records::ReferenceRow r;
  r.time_us = time_us;
  r.position_ned_m = x.position_ned_m;
  r.velocity_body_m_s = x.velocity_body_m_s;
  r.euler_rad = vehicle::euler_rad(x);
  r.rate_body_rad_s = x.rate_body_rad_s;
  r.q_ned_body = x.q_ned_body;
  r.velocity_ned_m_s = x.q_ned_body * x.velocity_body_m_s;  // (3-4)
  r.gyro_bias_rad_s = t.gyro_bias_rad_s;
  r.acc_bias_m_s2 = t.acc_bias_m_s2;
  r.rotor_speed_rad_s = x.rotor_speed_rad_s;
  return r;
}

const std::vector<std::string>& commands_csv_columns() {
  static const std::vector<std::string> cols = {
      "t_s",          "U1_N",         "U2_N",         "U3_N",         "U4_N_m",
      "omega_cmd_1_rad_s", "omega_cmd_2_rad_s", "omega_cmd_3_rad_s", "omega_cmd_4_rad_s",
      "omega_1_rad_s", "omega_2_rad_s", "omega_3_rad_s", "omega_4_rad_s",
      "u_motor_1_V",  "u_motor_2_V",  "u_motor_3_V",  "u_motor_4_V",
      "saturated_1",  "saturated_2",  "saturated_3",  "saturated_4",
      "x_d_m",        "y_d_m",        "z_d_m",        "psi_d_rad",    "phi_d_rad",   "theta_d_rad"};
  return cols;
}

void append_command_cells(const CommandRecord& r, std::vector<double>& out) {
  const auto& o = r.output;
  out.insert(out.end(), {math::to_seconds(r.time_us),
                         o.U(0), o.U(1), o.U(2), o.U(3),
                         o.rotor_speed_cmd_rad_s(0), o.rotor_speed_cmd_rad_s(1), o.rotor_speed_cmd_rad_s(2), o.rotor_speed_cmd_rad_s(3),
                         r.rotor_speed_rad_s(0), r.rotor_speed_rad_s(1), r.rotor_speed_rad_s(2), r.rotor_speed_rad_s(3),
                         r.motor_voltage_V(0), r.motor_voltage_V(1), r.motor_voltage_V(2), r.motor_voltage_V(3),
                         o.saturated[0] ? 1.0 : 0.0, o.saturated[1] ? 1.0 : 0.0, o.saturated[2] ? 1.0 : 0.0, o.saturated[3] ? 1.0 : 0.0,
                         r.reference.position_ned_m(0), r.reference.position_ned_m(1), r.reference.position_ned_m(2),
                         r.reference.psi_rad, o.phi_d, o.theta_d});
}

namespace {

// The files of a flight (empty out_dir: none), open from the start of the flight to its end.
struct FlightFiles {
  std::unique_ptr<records::ReferenceCsvWriter> truth;
  std::unique_ptr<io::CsvWriter> commands;
  std::unique_ptr<records::SensorCsvWriter> sensors;
  std::unique_ptr<records::EstimateCsvWriter> estimate;  // fly_on: estimate only
  std::vector<double> command_row;                       // commands.csv's row buffer

  bool open() const { return truth != nullptr; }
};

FlightFiles open_outputs(const std::string& out_dir, const records::LogMetadata& meta, bool on_estimate) {
  FlightFiles f;
  if (out_dir.empty()) return f;
  f.truth = std::make_unique<records::ReferenceCsvWriter>(out_dir + "/truth.csv");
  f.commands = std::make_unique<io::CsvWriter>(out_dir + "/commands.csv", commands_csv_columns());
  f.sensors = std::make_unique<records::SensorCsvWriter>(out_dir + "/sensors.csv", records::sensor_columns(meta));
  if (on_estimate) {
    f.estimate = std::make_unique<records::EstimateCsvWriter>(out_dir + "/estimate.csv", estimation::full_filter_schema());
  }
  return f;
}

void write_command_row(FlightFiles& f, const CommandRecord& r) {
  f.command_row.clear();
  append_command_cells(r, f.command_row);
  f.commands->row(f.command_row.data(), f.command_row.size());
}

// Running sums of the tracking and estimate errors at the truth log times after the release.
struct FlightScores {
  std::optional<estimation::VerdictBuilder> verdict;  // fly_on: estimate
  double tracking_sq{0.0};
  std::uint64_t tracked{0};
  double estimate_position_sq{0.0};
  double estimate_attitude_sq{0.0};

  void add(FlightSummary& sum, const control::Trajectory& trajectory, const EstimatorSource* estimator,
           std::uint64_t time_us, const vehicle::VehicleState& x) {
    if (time_us < sum.hold_us) return;  // held still before: nothing to track
    const control::Reference ref = trajectory.sample(math::to_seconds(time_us));
    const double e = (x.position_ned_m - ref.position_ned_m).norm();
    tracking_sq += e * e;
    sum.tracking_max_m = std::max(sum.tracking_max_m, e);
    ++tracked;
    if (estimator == nullptr || !estimator->initialised()) return;
    const auto& xe = estimator->filter().state();
    const double ep = (xe.segment<3>(estimation::kNavX) - x.position_ned_m).norm();
    estimate_position_sq += ep * ep;
    sum.estimate_position_max_m = std::max(sum.estimate_position_max_m, ep);
    // The attitude error's whole angle (the BROAD metric, as `quadnav estimate` and sweep score it).
    const double ea = math::attitude_error_earth(estimator->filter().attitude(),
                                                 math::quat_from_euler(vehicle::euler_rad(x))).total_rad;
    estimate_attitude_sq += ea * ea;
    sum.estimate_attitude_max_rad = std::max(sum.estimate_attitude_max_rad, ea);
    ++sum.estimate_scored_rows;
  }
};

// Flies the whole scenario; every truth row, command, sensor sample and estimate goes to the
// files, the recorders and the scores as it happens.
void fly_and_observe(Simulator& sim, EstimatorSource* estimator, FlightFiles& files,
                     const std::vector<FlightRecorder*>& recorders, FlightScores& scores, FlightSummary& sum) {
  if (estimator) {
    const records::EstimateSchema& schema = estimation::full_filter_schema();
    std::vector<std::string> kinds;
    std::vector<int> dof;
    for (const auto& k : schema.kinds) {
      kinds.push_back(k.name);
      dof.push_back(k.dim());
    }
    scores.verdict.emplace(estimation::VerdictConfig{}, schema.validity, kinds, dof);
    estimator->set_step_observer([&](const EstimatorStep& step) {
      if (step.row == nullptr) return;
      ++sum.estimate_rows;
      if (files.estimate) files.estimate->write(*step.row);
      const std::vector<double>& c = step.row->cells();
      std::vector<bool> valid(schema.validity.size());
      std::vector<double> nis(schema.kinds.size());
      for (std::size_t g = 0; g < valid.size(); ++g) valid[g] = c[schema.validity_offset() + g] == 1.0;
      for (std::size_t k = 0; k < nis.size(); ++k) nis[k] = c[schema.nis_offset() + k];
      scores.verdict->add_row(step.time_us, valid, std::numeric_limits<double>::quiet_NaN(), 0, nis);
    });
  }
  SimObservers obs;
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth& sample) {
    ++sum.truth_rows;
    scores.add(sum, sim.trajectory(), estimator, time_us, x);
    if (files.truth) files.truth->write(truth_row(time_us, x, sample));
  };
  if (files.open() || !recorders.empty()) {
    obs.command = [&](const CommandRecord& r) {
      if (files.open()) write_command_row(files, r);
      for (FlightRecorder* rec : recorders) rec->on_command(r);
    };
    obs.sensors = [&](const sensors::SimulatedSample& s) {
      if (files.open()) files.sensors->write(s.measured);
      ++sum.sensor_rows;
      // Observers run before the step advances the state: truth() is the state at s.time_us.
      for (FlightRecorder* rec : recorders) rec->on_sensors(s, sim.truth());
    };
  }
  sim.run(obs);
}

// The flight's figures once it has landed: counts, tracking, final errors, estimate scores.
void score_flight(const Scenario& scenario, const Simulator& sim, const EstimatorSource* estimator,
                  FlightScores& scores, FlightSummary& sum) {
  sum.duration_s = math::to_seconds(sim.time_us());
  sum.controller_ticks = sim.controller_ticks();
  sum.saturated_ticks = sim.saturated_ticks();
  sum.tracking_rms_m = scores.tracked ? std::sqrt(scores.tracking_sq / static_cast<double>(scores.tracked)) : 0.0;
  if (sum.estimate_scored_rows > 0) {
    const double n = static_cast<double>(sum.estimate_scored_rows);
    sum.estimate_position_rmse_m = std::sqrt(scores.estimate_position_sq / n);
    sum.estimate_attitude_rmse_rad = std::sqrt(scores.estimate_attitude_sq / n);
  }
  if (estimator) {
    sum.estimate_faults = estimator->faults();
    scores.verdict->add_events(estimator->events());
    estimation::add_fault_degradations(sum.estimate_faults, 0, *scores.verdict);
    sum.estimate_verdict = scores.verdict->finish();
  }
  const control::Waypoint& last = scenario.waypoints.back();
  sum.final_error_m = (sim.truth().position_ned_m - last.position_ned_m).norm();
  sum.final_yaw_error_rad = math::wrap_pi(vehicle::euler_rad(sim.truth())(2) - last.psi_rad);
}

void commit_outputs(FlightFiles& files, const std::string& out_dir, const records::LogMetadata& meta) {
  if (!files.open()) return;
  files.truth->commit();
  files.commands->commit();
  files.sensors->commit();
  records::write_metadata(out_dir + "/meta.yaml", meta);
  if (files.estimate) files.estimate->commit();
}

io::JsonObject estimation_json(const Scenario& scenario, const EstimatorSource& estimator, const FlightSummary& sum) {
  io::JsonObject e;
  e.add("filter", "full").add("ir", estimation::ir_mask_name(estimator.config().ir));
  e.add("gate", scenario.estimator.gate);
  e.add("hold_s", math::to_seconds(sum.hold_us));
  e.add("init_samples", estimator.init_samples());
  e.add("rows", static_cast<unsigned long long>(sum.estimate_rows));
  e.add("scored_rows", static_cast<unsigned long long>(sum.estimate_scored_rows));
  e.add("position_rmse_m", sum.estimate_position_rmse_m).add("position_max_m", sum.estimate_position_max_m);
  e.add("attitude_rmse_rad", sum.estimate_attitude_rmse_rad).add("attitude_max_rad", sum.estimate_attitude_max_rad);
  e.add("attitude_rmse_deg", math::rad_to_deg(sum.estimate_attitude_rmse_rad));
  io::JsonObject measurements;
  const char* kinds[] = {"mag", "ir_x1", "ir_x2", "ir_y1", "ir_y2", "ir_z1", "ir_z2"};
  for (int k = 0; k < estimation::kFullKinds; ++k) {
    const auto& st = estimator.filter().stats(static_cast<estimation::FullMeasurementKind>(k));
    io::JsonObject m;
    m.add("accepted", static_cast<unsigned long long>(st.accepted)).add("rejected", static_cast<unsigned long long>(st.rejected));
    m.add("ambiguous", static_cast<unsigned long long>(st.ambiguous));
    m.add("mean_nis", st.mean_nis());
    measurements.add(kinds[k], m);
  }
  e.add("measurements", measurements);
  e.add("faults", sum.estimate_faults.json());
  e.add("profile", estimation::profile_name(scenario.estimator.profile));
  if (sum.estimate_verdict) {
    e.add("verdict", estimation::verdict_name(sum.estimate_verdict->verdict));
    e.add("verdict_detail", sum.estimate_verdict->json());
  }
  return e;
}

void write_summary_json(const std::string& path, const Scenario& scenario, const EstimatorSource* estimator,
                        const std::vector<FlightRecorder*>& recorders, const FlightSummary& sum) {
  io::JsonObject j;
  j.add("scenario", scenario.name).add("source", scenario.source);
  j.add("seed", static_cast<unsigned long long>(scenario.seed));
  j.add("model", scenario.vehicle.fidelity == vehicle::ModelFidelity::kComplete ? "complete" : "simplified");
  j.add("duration_s", sum.duration_s);
  j.add("fly_on", estimator ? "estimate" : "truth");
  io::JsonObject tracking;
  tracking.add("rms_m", sum.tracking_rms_m).add("max_m", sum.tracking_max_m);
  tracking.add("final_error_m", sum.final_error_m).add("final_yaw_error_rad", sum.final_yaw_error_rad);
  j.add("tracking", tracking);
  io::JsonObject counts;
  counts.add("truth_rows", static_cast<unsigned long long>(sum.truth_rows));
  counts.add("sensor_rows", static_cast<unsigned long long>(sum.sensor_rows));
  counts.add("controller_ticks", static_cast<unsigned long long>(sum.controller_ticks));
  counts.add("saturated_ticks", static_cast<unsigned long long>(sum.saturated_ticks));
  j.add("counts", counts);
  if (estimator) j.add("estimation", estimation_json(scenario, *estimator, sum));
  for (const FlightRecorder* rec : recorders) rec->add_to_summary(j);
  io::JsonObject perf;
  perf.add("wall_time_s", sum.wall_time_s).add("real_time_factor", sum.real_time_factor);
  j.add("performance", perf);
  io::write_text_file(path, j.str() + "\n");
}

}  // namespace

FlightSummary fly(const Scenario& scenario, const std::string& out_dir, const std::vector<FlightRecorder*>& recorders) {
  const auto wall_start = std::chrono::steady_clock::now();
  // The loop, with the full filter in it when flown on the estimate (the simulator owns it).
  std::unique_ptr<EstimatorSource> owned_source;
  if (scenario.fly_on == FlyOn::kEstimate) owned_source = std::make_unique<EstimatorSource>(estimator_source_config(scenario));
  EstimatorSource* estimator = owned_source.get();
  Simulator sim(scenario, std::move(owned_source));

  const records::LogMetadata meta = log_metadata(scenario);
  FlightFiles files = open_outputs(out_dir, meta, estimator != nullptr);
  FlightSummary sum;
  sum.hold_us = sim.hold_us();
  FlightScores scores;
  fly_and_observe(sim, estimator, files, recorders, scores, sum);
  score_flight(scenario, sim, estimator, scores, sum);

  commit_outputs(files, out_dir, meta);
  for (FlightRecorder* rec : recorders) rec->finish(sim.time_us());
  sum.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  sum.real_time_factor = sum.wall_time_s > 0 ? sum.duration_s / sum.wall_time_s : 0.0;
  if (files.open()) write_summary_json(out_dir + "/summary.json", scenario, estimator, recorders, sum);
  return sum;
}

}  // namespace quadnav::sim
