#pragma once
// One simulated flight kept in memory as the logs the offline estimator reads (records::SensorLog
// and a truth records::ReferenceLog), without the CSV round trip: what Monte Carlo tests and the
// sensor-set sweep run thousands of times. The values are the simulator's doubles; a log written
// by `quadnav simulate` and read back differs from these only by the CSV's 17 significant digits.

#include <functional>
#include <vector>

#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::sim {

struct FlightLog {
  records::SensorLog sensors;   // one row per time at which any sensor sampled (sensors.csv)
  records::ReferenceLog truth;  // at the scenario's log rate, with the true sensor biases (truth.csv)
  records::LogMetadata metadata;  // what `fly` writes to meta.yaml
  FlightSummary summary;       // tracking figures as `fly` computes them (no files, no wall time)
};

/// Flies the scenario (validated first, std::invalid_argument) and returns its logs; `on_command`,
/// if given, sees every controller tick (a commands.csv row: append_command_cells, flight.hpp).
FlightLog fly_in_memory(const Scenario& scenario, const std::function<void(const CommandRecord&)>& on_command = nullptr);

}  // namespace quadnav::sim
