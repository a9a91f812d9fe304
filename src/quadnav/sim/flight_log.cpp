#include "quadnav/sim/flight_log.hpp"

#include <algorithm>
#include <cmath>

#include "quadnav/math/time.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {

FlightLog fly_in_memory(const Scenario& scenario, const std::function<void(const CommandRecord&)>& on_command) {
  Simulator sim(scenario);
  FlightLog log;
  log.sensors.file = "<simulated: " + scenario.name + ">";
  log.truth.file = log.sensors.file;
  log.metadata = log_metadata(scenario);
  log.sensors.columns = records::sensor_columns(log.metadata);
  const auto expected_rows = static_cast<std::size_t>(scenario.duration_s * scenario.rates.log_hz) + 2;
  log.truth.rows.reserve(expected_rows);

  double sq_err = 0.0;
  FlightSummary& sum = log.summary;
  SimObservers obs;
  obs.truth = [&](std::uint64_t time_us, const vehicle::VehicleState& x, const sensors::SampleTruth& sample) {
    const control::Reference ref = sim.trajectory().sample(math::to_seconds(time_us));
    const double e = (x.position_ned_m - ref.position_ned_m).norm();
    sq_err += e * e;
    sum.tracking_max_m = std::max(sum.tracking_max_m, e);
    ++sum.truth_rows;
    // The final state is reported again at the end time; the reference log keeps increasing times.
    if (!log.truth.rows.empty() && log.truth.rows.back().time_us >= time_us) return;
    log.truth.rows.push_back(truth_row(time_us, x, sample));
  };
  obs.command = on_command;
  obs.sensors = [&](const sensors::SimulatedSample& s) {
    log.sensors.rows.push_back(s.measured);
    log.sensors.rows.back().line = log.sensors.rows.size() + 1;  // the line it would have in sensors.csv
    ++sum.sensor_rows;
  };
  sim.run(obs);

  sum.duration_s = math::to_seconds(sim.time_us());
  sum.controller_ticks = sim.controller_ticks();
  sum.saturated_ticks = sim.saturated_ticks();
  sum.tracking_rms_m = sum.truth_rows ? std::sqrt(sq_err / static_cast<double>(sum.truth_rows)) : 0.0;
  const control::Waypoint& last = scenario.waypoints.back();
  sum.final_error_m = (sim.truth().position_ned_m - last.position_ned_m).norm();
  sum.final_yaw_error_rad = math::wrap_pi(vehicle::euler_rad(sim.truth())(2) - last.psi_rad);
  return log;
}

}  // namespace quadnav::sim
