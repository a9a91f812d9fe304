#pragma once
// A quadnav run as a PX4 ULog (docs/log-format.md, "Exporting a ULog"), for PlotJuggler, Flight
// Review and pyulog: the sensors, the estimate and the truth under PX4's topic and field names,
// units and frames (sensor_combined, vehicle_magnetometer, distance_sensor per IR ranger,
// vehicle_attitude, vehicle_local_position, their _groundtruth twins, actuator_outputs,
// vehicle_local_position_setpoint, vehicle_attitude_setpoint), and every column of estimate.csv, truth.csv and commands.csv
// in topics of quadnav's own (quadnav_estimate, quadnav_truth, quadnav_commands).
//
// The conversions are the import's inverted (px4_topics.hpp holds the constants both use): the
// frames are the same (body FRD, earth NED), the magnetometer in uT is divided by 100 to gauss,
// and a PX4 time is t_us + time_origin_us, so that `quadnav import ulog` of the file gives back the
// sensors and the estimate (as its reference) to float precision.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadnav/records/metadata.hpp"

namespace quadnav::ulog {

/// Columns of commands.csv that have a PX4 topic (sim::commands_csv_columns() names them; the
/// export's CLI test checks them on a simulated run).
struct CommandColumns {
  std::vector<std::string> motors{"omega_cmd_1_rad_s", "omega_cmd_2_rad_s", "omega_cmd_3_rad_s", "omega_cmd_4_rad_s"};
  std::vector<std::string> position_setpoint{"x_d_m", "y_d_m", "z_d_m", "psi_d_rad"};  // x, y, z, yaw
  std::vector<std::string> attitude_setpoint{"phi_d_rad", "theta_d_rad", "psi_d_rad"};  // Euler 3-2-1
};

/// The files of a run; an empty path: the run has no such file.
struct ExportSources {
  std::string sensors, estimate, truth, commands;  // sensors.csv, estimate.csv, truth.csv or reference.csv, commands.csv
  std::optional<records::LogMetadata> meta;         // the log's metadata, if found
  std::string software;     // ver_sw: quadnav's version and commit
  std::string description;  // what the run is (its directory), an info message
  std::string verdict;      // the estimate's verdict (summary.json), if any
  CommandColumns command_columns;
};

/// Where a PX4 time is t_us + this when the log's metadata gives no source.time_origin_us (an
/// imported log gets its own PX4 times back): PX4's times count from boot and are never 0 (the
/// reader takes a zero time as "not set"), so the run is placed 1 s after a boot.
inline constexpr std::uint64_t kDefaultTimeOrigin_us = 1'000'000;

struct ExportedTopic {
  std::string name;
  std::uint8_t multi_id{0};
  std::size_t messages{0};
  std::string source;  // the file and columns it came from
};

struct Export {
  std::string bytes;  // the ULog file
  std::uint64_t time_origin_us{0};
  std::vector<ExportedTopic> topics;  // in subscription order
};

/// Builds the ULog of a run. Throws io::InputError (naming the file, line and column) for bad
/// input: a file that does not read, a column name that cannot be a ULog field (not a C identifier).
Export export_px4(const ExportSources& sources);

}  // namespace quadnav::ulog
