#pragma once
// One simulated flight from a scenario to the files of the design: truth.csv, commands.csv,
// sensors.csv and summary.json in an output directory.

#include <cstdint>
#include <string>

#include "quadnav/records/reference.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/sensors/suite.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/sim/scenario.hpp"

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
  // The downlink stream (scenario telemetry.raw_bin): packs and bytes of raw.bin, bytes damaged.
  std::uint64_t raw_packs{0};
  std::uint64_t raw_bytes{0};
  std::uint64_t raw_corrupted_bytes{0};
  // fly_on: estimate (0 otherwise): the hold before the release, filter steps (estimate.csv rows),
  // and the in-loop estimate against the truth at the log times after the release: RMS and max of
  // the 3-D position error, RMS over the three Euler angles (wrapped) and max of any.
  std::uint64_t hold_us{0};
  std::uint64_t estimate_rows{0};
  std::uint64_t estimate_scored_rows{0};
  double estimate_position_rmse_m{0.0};
  double estimate_position_max_m{0.0};
  double estimate_attitude_rmse_rad{0.0};
  double estimate_attitude_max_rad{0.0};
  estimation::FaultSummary estimate_faults{};  // the in-loop filter's fault counts and supervisor resets
  double wall_time_s{0.0};
  double real_time_factor{0.0};  // simulated seconds per wall second (including file output)
};

/// Flies the scenario. With an empty out_dir nothing is written (the summary is still computed).
/// The logs' metadata (log_metadata(scenario)) goes to out_dir/meta.yaml.
/// Files are written atomically: none appears until it is complete. With telemetry.raw_bin the
/// downlink byte stream goes to out_dir/raw.bin (sim/raw_stream.hpp). With fly_on: estimate the
/// controller flies on sim::EstimatorSource and out_dir/estimate.csv is written too; the tracking
/// figures then count from the release (after the hold). Throws sim::EstimatorDiverged (nothing
/// written) when the in-loop filter fails.
FlightSummary fly(const Scenario& scenario, const std::string& out_dir);

/// The truth.csv record of a state and its sample's truth (the sensors' true biases).
records::ReferenceRow truth_row(std::uint64_t time_us, const vehicle::VehicleState& state,
                                const sensors::SampleTruth& sample_truth);

/// Column names of commands.csv (design "Files").
const std::vector<std::string>& commands_csv_columns();

}  // namespace quadnav::sim
