#include "quadnav/sim/flight_log.hpp"

#include <algorithm>
#include <cmath>

#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {

FlightLog fly_in_memory(const Scenario& scenario) {
  Simulator sim(scenario);
  FlightLog log;
  log.sensors.file = "<simulated: " + scenario.name + ">";
  log.truth.file = log.sensors.file;
  log.sensors.mag_unit = scenario.sensors.mag.enabled ? "norm" : "";
  for (std::size_t k = 0; k < scenario.sensors.ir.size() && k < log.sensors.ir_columns.size(); ++k) {
    log.sensors.ir_columns[k] = scenario.sensors.ir[k].enabled;
  }
  const auto expected_rows = static_cast<std::size_t>(scenario.duration_s * scenario.rates.log_hz) + 2;
  log.truth.rows.reserve(expected_rows);

  double sq_err = 0.0;
  FlightSummary& sum = log.summary;
  SimObservers obs;
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SensorSample& sample) {
    const control::Reference ref = sim.trajectory().sample(static_cast<double>(time_us) * 1e-6);
    const double e = (x.position_ned_m - ref.position_ned_m).norm();
    sq_err += e * e;
    sum.tracking_max_m = std::max(sum.tracking_max_m, e);
    ++sum.truth_rows;
    // The final state is reported again at the end time; the reference log keeps increasing times.
    if (!log.truth.rows.empty() && log.truth.rows.back().time_us >= time_us) return;
    replay::ReferenceRow r;
    r.time_us = time_us;
    r.position_ned_m = x.position_ned_m;
    r.velocity_body_m_s = x.velocity_body_m_s;
    r.euler_rad = vehicle::euler_rad(x);
    r.q_ned_body = x.q_ned_body;
    r.gyro_bias_rad_s = sample.gyro_bias_rad_s;
    r.acc_bias_m_s2 = sample.acc_bias_m_s2;
    log.truth.rows.push_back(r);
  };
  obs.sensors = [&](const sensors::SensorSample& s) {
    replay::SensorRow r;
    r.time_us = s.time_us;
    r.line = log.sensors.rows.size() + 2;  // the line it would have in sensors.csv
    r.gyro_rad_s = s.gyro_rad_s;
    r.acc_m_s2 = s.acc_m_s2;
    r.mag = s.mag_norm;
    std::copy(s.ir_m.begin(), s.ir_m.end(), r.ir_m.begin());
    log.sensors.rows.push_back(r);
    ++sum.sensor_rows;
  };
  sim.run(obs);

  sum.duration_s = static_cast<double>(sim.time_us()) * 1e-6;
  sum.controller_ticks = sim.controller_ticks();
  sum.saturated_ticks = sim.saturated_ticks();
  sum.tracking_rms_m = sum.truth_rows ? std::sqrt(sq_err / static_cast<double>(sum.truth_rows)) : 0.0;
  const control::Waypoint& last = scenario.waypoints.back();
  sum.final_error_m = (sim.truth().position_ned_m - last.position_ned_m).norm();
  sum.final_yaw_error_rad = math::wrap_pi(vehicle::euler_rad(sim.truth())(2) - last.psi_rad);
  return log;
}

}  // namespace quadnav::sim
