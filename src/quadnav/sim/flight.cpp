#include "quadnav/sim/flight.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/estimate_csv.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/raw_stream.hpp"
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

FlightSummary fly(const Scenario& scenario, const std::string& out_dir) {
  const auto wall_start = std::chrono::steady_clock::now();
  const bool on_estimate = scenario.fly_on == FlyOn::kEstimate;
  std::unique_ptr<EstimatorSource> owned_source;
  if (on_estimate) owned_source = std::make_unique<EstimatorSource>(estimator_source_config(scenario));
  EstimatorSource* estimator = owned_source.get();
  Simulator sim(scenario, std::move(owned_source));
  const bool write = !out_dir.empty();

  const records::LogMetadata meta = log_metadata(scenario);
  std::unique_ptr<io::CsvWriter> commands_csv;
  std::unique_ptr<records::ReferenceCsvWriter> truth_csv;
  std::unique_ptr<records::SensorCsvWriter> sensors_csv;
  if (write) {
    truth_csv = std::make_unique<records::ReferenceCsvWriter>(out_dir + "/truth.csv");
    commands_csv = std::make_unique<io::CsvWriter>(out_dir + "/commands.csv", commands_csv_columns());
    sensors_csv = std::make_unique<records::SensorCsvWriter>(out_dir + "/sensors.csv", records::sensor_columns(meta));
  }
  std::unique_ptr<io::AtomicFile> raw_bin;
  std::unique_ptr<RawStream> raw;
  if (write && scenario.telemetry.raw_bin) {
    raw_bin = std::make_unique<io::AtomicFile>(out_dir + "/raw.bin");
    raw = std::make_unique<RawStream>(raw_stream_config(scenario), scenario.sensors, scenario.seed,
                                      [&raw_bin](std::span<const std::uint8_t> bytes) {
                                        raw_bin->write(std::string_view(reinterpret_cast<const char*>(bytes.data()),
                                                                        bytes.size()));
                                      });
  }

  FlightSummary sum;
  sum.hold_us = sim.hold_us();
  double sq_err = 0.0;
  std::uint64_t tracked = 0;
  double est_pos_sq = 0.0, est_att_sq = 0.0;
  std::vector<double> row;
  std::unique_ptr<records::EstimateCsvWriter> estimate_csv;
  if (estimator) {
    if (write) {
      estimate_csv = std::make_unique<records::EstimateCsvWriter>(out_dir + "/estimate.csv",
                                                                  estimation::full_filter_schema());
    }
    estimator->set_step_observer([&](const EstimatorStep& step) {
      if (step.row == nullptr) return;
      ++sum.estimate_rows;
      if (estimate_csv) estimate_csv->write(*step.row);
    });
  }
  SimObservers obs;
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth& sample) {
    const double t = math::to_seconds(time_us);
    ++sum.truth_rows;
    if (time_us >= sum.hold_us) {  // held still before: nothing to track
      const control::Reference ref = sim.trajectory().sample(t);
      const double e = (x.position_ned_m - ref.position_ned_m).norm();
      sq_err += e * e;
      sum.tracking_max_m = std::max(sum.tracking_max_m, e);
      ++tracked;
      if (estimator && estimator->initialised()) {
        const auto& xe = estimator->filter().state();
        const double ep = (xe.segment<3>(estimation::kNavX) - x.position_ned_m).norm();
        est_pos_sq += ep * ep;
        sum.estimate_position_max_m = std::max(sum.estimate_position_max_m, ep);
        const Eigen::Vector3d eul_true = vehicle::euler_rad(x);
        for (int i = 0; i < 3; ++i) {
          const double ea = math::wrap_pi(xe(estimation::kNavPhi + i) - eul_true(i));
          est_att_sq += ea * ea;
          sum.estimate_attitude_max_rad = std::max(sum.estimate_attitude_max_rad, std::abs(ea));
        }
        ++sum.estimate_scored_rows;
      }
    }
    if (truth_csv) truth_csv->write(truth_row(time_us, x, sample));
  };
  if (write) {
    obs.command = [&](const CommandRecord& r) {
      const auto& o = r.output;
      row = {static_cast<double>(r.time_us) * 1e-6,
             o.U(0), o.U(1), o.U(2), o.U(3),
             o.rotor_speed_cmd_rad_s(0), o.rotor_speed_cmd_rad_s(1), o.rotor_speed_cmd_rad_s(2), o.rotor_speed_cmd_rad_s(3),
             r.rotor_speed_rad_s(0), r.rotor_speed_rad_s(1), r.rotor_speed_rad_s(2), r.rotor_speed_rad_s(3),
             r.motor_voltage_V(0), r.motor_voltage_V(1), r.motor_voltage_V(2), r.motor_voltage_V(3),
             o.saturated[0] ? 1.0 : 0.0, o.saturated[1] ? 1.0 : 0.0, o.saturated[2] ? 1.0 : 0.0, o.saturated[3] ? 1.0 : 0.0,
             r.reference.position_ned_m(0), r.reference.position_ned_m(1), r.reference.position_ned_m(2),
             r.reference.psi_rad, o.phi_d, o.theta_d};
      commands_csv->row(row.data(), row.size());
      if (raw) raw->on_command(r);
    };
    obs.sensors = [&](const sensors::SimulatedSample& s) {
      sensors_csv->write(s.measured);
      ++sum.sensor_rows;
      // Observers run before the step advances the state: truth() is the pose at s.time_us.
      if (raw) raw->on_sensors(s.measured, sim.truth().position_ned_m, sim.truth().q_ned_body);
    };
  }
  sim.run(obs);

  sum.duration_s = static_cast<double>(sim.time_us()) * 1e-6;
  sum.controller_ticks = sim.controller_ticks();
  sum.saturated_ticks = sim.saturated_ticks();
  sum.tracking_rms_m = tracked ? std::sqrt(sq_err / static_cast<double>(tracked)) : 0.0;
  if (sum.estimate_scored_rows > 0) {
    const double n = static_cast<double>(sum.estimate_scored_rows);
    sum.estimate_position_rmse_m = std::sqrt(est_pos_sq / n);
    sum.estimate_attitude_rmse_rad = std::sqrt(est_att_sq / (3.0 * n));
  }
  if (estimator) sum.estimate_faults = estimator->faults();
  const control::Waypoint& last = scenario.waypoints.back();
  sum.final_error_m = (sim.truth().position_ned_m - last.position_ned_m).norm();
  sum.final_yaw_error_rad = math::wrap_pi(vehicle::euler_rad(sim.truth())(2) - last.psi_rad);

  if (write) {
    truth_csv->commit();
    commands_csv->commit();
    sensors_csv->commit();
    records::write_metadata(out_dir + "/meta.yaml", meta);
    if (estimate_csv) estimate_csv->commit();
  }
  if (raw) {
    raw->finish(sim.time_us());
    raw_bin->commit();
    sum.raw_packs = raw->counters().packs;
    sum.raw_bytes = raw->counters().bytes;
    sum.raw_corrupted_bytes = raw->counters().corrupted_bytes;
  }
  sum.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  sum.real_time_factor = sum.wall_time_s > 0 ? sum.duration_s / sum.wall_time_s : 0.0;
  if (write) {
    io::JsonObject j;
    j.add("scenario", scenario.name).add("source", scenario.source);
    j.add("seed", static_cast<unsigned long long>(scenario.seed));
    j.add("model", scenario.vehicle.fidelity == vehicle::ModelFidelity::kComplete ? "complete" : "simplified");
    j.add("duration_s", sum.duration_s);
    j.add("fly_on", on_estimate ? "estimate" : "truth");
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
    if (estimator) {
      io::JsonObject e;
      e.add("filter", "full").add("ir", estimation::ir_mask_name(estimator->config().ir));
      e.add("gate", scenario.estimator.gate);
      e.add("hold_s", static_cast<double>(sum.hold_us) * 1e-6);
      e.add("init_samples", estimator->init_samples());
      e.add("rows", static_cast<unsigned long long>(sum.estimate_rows));
      e.add("scored_rows", static_cast<unsigned long long>(sum.estimate_scored_rows));
      e.add("position_rmse_m", sum.estimate_position_rmse_m).add("position_max_m", sum.estimate_position_max_m);
      e.add("attitude_rmse_rad", sum.estimate_attitude_rmse_rad).add("attitude_max_rad", sum.estimate_attitude_max_rad);
      e.add("attitude_rmse_deg", sum.estimate_attitude_rmse_rad * 180.0 / 3.14159265358979323846);
      io::JsonObject rejected;
      const char* kinds[] = {"mag", "ir_x1", "ir_x2", "ir_y1", "ir_y2", "ir_z1", "ir_z2"};
      for (int k = 0; k < estimation::kFullKinds; ++k) {
        const auto& st = estimator->filter().stats(static_cast<estimation::FullMeasurementKind>(k));
        io::JsonObject m;
        m.add("accepted", static_cast<unsigned long long>(st.accepted)).add("rejected", static_cast<unsigned long long>(st.rejected));
        m.add("ambiguous", static_cast<unsigned long long>(st.ambiguous));
        m.add("mean_nis", st.mean_nis());
        rejected.add(kinds[k], m);
      }
      e.add("measurements", rejected);
      e.add("faults", sum.estimate_faults.json());
      j.add("estimation", e);
    }
    if (raw) {
      io::JsonObject t;
      t.add("downlink_rate_hz", raw->config().downlink_rate_hz);
      t.add("packs", static_cast<unsigned long long>(sum.raw_packs));
      t.add("bytes", static_cast<unsigned long long>(sum.raw_bytes));
      t.add("byte_error_rate", raw->config().byte_error_rate);
      t.add("corrupted_bytes", static_cast<unsigned long long>(sum.raw_corrupted_bytes));
      t.add("clipped_values", static_cast<unsigned long long>(raw->counters().clipped_values));
      t.add("ir_interference_p", raw->config().interference.p_start);
      unsigned long long updates = 0, interfered = 0, no_target = 0;
      for (std::size_t k = 0; k < raw->counters().ir_updates.size(); ++k) {
        updates += raw->counters().ir_updates[k];
        interfered += raw->counters().ir_interfered[k];
        no_target += raw->counters().ir_no_target[k];
      }
      t.add("ir_updates", updates).add("ir_interfered", interfered).add("ir_no_target", no_target);
      j.add("telemetry", t);
    }
    io::JsonObject perf;
    perf.add("wall_time_s", sum.wall_time_s).add("real_time_factor", sum.real_time_factor);
    j.add("performance", perf);
    io::write_text_file(out_dir + "/summary.json", j.str() + "\n");
  }
  return sum;
}

}  // namespace quadnav::sim
