#pragma once
// One simulated flight from a scenario to the files of the design: truth.csv, commands.csv,
// sensors.csv, meta.yaml, summary.json (and estimate.csv when flown on the estimate) in an output
// directory, plus what the flight's recorders write.

#include <cstdint>
#include <string>
#include <vector>

#include "quadnav/records/reference.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/sensors/suite.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::io {
class JsonObject;
}

namespace quadnav::sim {

struct FlightSummary {
  double duration_s{0.0};
  std::uint64_t truth_rows{0};
  std::uint64_t sensor_rows{0};
  std::uint64_t controller_ticks{0};
  std::uint64_t saturated_ticks{0};
  // Position tracking against the trajectory's reference, at the log times [m].
  double tracking_rms_m{0.0};
  double tracking_max_m{0.0};
  // Distance from the final position to the last waypoint, and yaw error there.
  double final_error_m{0.0};
  double final_yaw_error_rad{0.0};
  // fly_on: estimate (0 otherwise): the hold before the release, filter steps (estimate.csv rows),
  // and the in-loop estimate against the truth at the log times after the release: RMS and max of
  // the 3-D position error, RMS and max of the attitude error's whole angle (the BROAD metric,
  // math::attitude_error_earth: the attitude RMSE of every command).
  std::uint64_t hold_us{0};
  std::uint64_t estimate_rows{0};
  std::uint64_t estimate_scored_rows{0};
  double estimate_position_rmse_m{0.0};
  double estimate_position_max_m{0.0};
  double estimate_attitude_rmse_rad{0.0};
  double estimate_attitude_max_rad{0.0};
  estimation::FaultSummary estimate_faults{};  // the in-loop filter's fault counts and supervisor resets
  // The in-loop estimate's verdict (estimation/validity.hpp): its validity flags and NIS, its
  // resets and faults (fly_on: estimate only).
  std::optional<estimation::VerdictBuilder::Result> estimate_verdict;
  double wall_time_s{0.0};
  double real_time_factor{0.0};  // simulated seconds per wall second (including file output)
};

/// More output of a flight that sim does not make itself: fly() feeds it every controller tick
/// and every logged sensor sample, and at the end lets it finish its file and add its section to
/// summary.json. hil::RawBinRecorder (the downlink stream, raw.bin) is one; the command line
/// attaches it, so that sim does not depend on the modules that model the downlink
/// (docs/architecture.md, "The raw stream").
class FlightRecorder {
 public:
  virtual ~FlightRecorder() = default;
  /// A controller tick (sim::SimObservers::command).
  virtual void on_command(const CommandRecord& record) = 0;
  /// A logged sensor sample, with the true state at its time (observers run before the step).
  virtual void on_sensors(const sensors::SimulatedSample& sample, const vehicle::VehicleState& truth) = 0;
  /// After the flight, once the logs are committed: the rest of the output up to end_time_us,
  /// committed. Not called when the flight throws (the output is then discarded with the recorder).
  virtual void finish(std::uint64_t end_time_us) = 0;
  /// Adds the recorder's section to summary.json (after "estimation", before "performance").
  virtual void add_to_summary(io::JsonObject& summary) const = 0;
};

/// Flies the scenario. With an empty out_dir nothing is written (the summary is still computed).
/// The logs' metadata (log_metadata(scenario)) goes to out_dir/meta.yaml.
/// Files are written atomically: none appears until it is complete. With fly_on: estimate the
/// controller flies on sim::EstimatorSource and out_dir/estimate.csv is written too; the tracking
/// figures then count from the release (after the hold). Throws sim::EstimatorDiverged (nothing
/// written) when the in-loop filter fails. Each recorder is fed the flight and finished after
/// it (telemetry.raw_bin is carried out by hil::raw_bin_recorder, which `quadnav simulate`
/// attaches; sim itself writes no raw.bin).
FlightSummary fly(const Scenario& scenario, const std::string& out_dir,
                  const std::vector<FlightRecorder*>& recorders = {});

/// The truth.csv record of a state and its sample's truth (the sensors' true biases).
records::ReferenceRow truth_row(std::uint64_t time_us, const vehicle::VehicleState& state,
                                const sensors::SampleTruth& sample_truth);

/// Column names of commands.csv (design "Files").
const std::vector<std::string>& commands_csv_columns();

/// Appends the commands.csv row of a controller tick (commands_csv_columns() order).
void append_command_cells(const CommandRecord& record, std::vector<double>& out);

}  // namespace quadnav::sim
