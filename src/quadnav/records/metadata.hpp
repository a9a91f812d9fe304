#pragma once
// Log metadata (docs/log-format.md): the setup a log was recorded in travels beside it as a small
// versioned YAML file, so that a program reading the log never has to guess it (the room, the
// magnetic reference, gravity, which IR sensors are on the vehicle and how they are mounted, the
// sample rates, and where the log came from). Every log quadnav writes carries one.
//
// Where it lives: beside the log's files, named after them. For a file named
// "<prefix>sensors.csv" (also truth.csv, reference.csv, estimate.csv) with an empty prefix or one
// ending in '.', '_' or '-', it is "<prefix>meta.yaml" (sensors.csv -> meta.yaml,
// trial_10.sensors.csv -> trial_10.meta.yaml); for any other "<name>.csv", "<name>.meta.yaml".

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::records {

inline constexpr int kLogFormatVersion = 1;

/// One infrared ranger on the vehicle.
struct IrSensorMetadata {
  std::string type{"GP2Y0A700K0F"};  // Sharp part (table 7-2), "A+B" for a fused pair (9-1-4)
  double min_range_m{1.0};           // readings are reported only inside [min, max]
  double max_range_m{5.5};
  double rate_hz{70.0};
  Eigen::Vector3d offset_body_m{0.0, 0.0, 0.0};  // mounting point from the CoG, body FRD
  std::optional<double> noise_sigma_m;            // if known (simulation)
};

struct TriadMetadata {
  std::optional<double> rate_hz;
  std::optional<double> full_scale;  // gyro [rad/s], accelerometer [m/s^2]: |value| at the rail
};

struct MagnetometerMetadata {
  std::string unit{"norm"};  // suffix of the mag_* columns
  bool normalised{true};     // each sample scaled to unit length (5-3-3)
  std::optional<double> rate_hz;
  // The reference field in the room frame: a unit vector, or inclination and declination (5-7).
  std::optional<Eigen::Vector3d> reference_ned;
  std::optional<double> inclination_rad;
  std::optional<double> declination_rad;
};

struct SourceMetadata {
  std::string tool;                 // e.g. "quadnav simulate"
  std::string version;              // the program's version
  std::string description;          // e.g. the scenario's name
  std::vector<std::string> inputs;  // files the log was made from
  std::optional<std::uint64_t> seed;
  // An imported log (quadnav import ulog): the source clock's time of t_s = 0 [us], and what the
  // recording system says of itself (e.g. a ULog's sys_name, ver_hw, ver_sw); empty: unknown.
  std::optional<std::uint64_t> time_origin_us;
  std::string system;
  std::string hardware;
  std::string software;
};

struct LogMetadata {
  int format{kLogFormatVersion};
  SourceMetadata source;
  std::optional<double> gravity_m_s2;
  std::optional<math::Room> room;                 // none: recorded outside a known box room
  std::optional<MagnetometerMetadata> magnetometer;  // none: the log has no magnetometer
  TriadMetadata gyro;
  TriadMetadata accelerometer;
  std::array<std::optional<IrSensorMetadata>, kIrCount> ir{};  // X1 ... Z2; empty: not on the vehicle

  // Filled by read_metadata: the file, and the line of every key read (for messages).
  std::string file;
  std::map<std::string, std::size_t> lines;

  /// "FILE:LINE (key)" of a key read from a file, "the log's metadata (key)" otherwise.
  std::string where(const std::string& key) const;
  /// Bit s set when IR sensor s is on the vehicle (estimation::IrMask's layout).
  std::uint8_t ir_mask() const;
};

/// This program's version (CMake's PROJECT_VERSION), for SourceMetadata::version.
std::string quadnav_version();

/// The metadata file of a log file (the rule above).
std::string metadata_path_for(const std::string& log_file);

/// Reads a metadata file. Unknown keys, a missing or newer `quadnav_log_format`, wrong types and
/// out-of-range values are io::InputError naming the file, the key and the line.
LogMetadata read_metadata(const std::string& path);
LogMetadata parse_metadata(const std::string& yaml, const std::string& source_name);
/// The metadata of `log_file` if its metadata file exists (read_metadata's errors otherwise).
std::optional<LogMetadata> find_metadata(const std::string& log_file);

/// The YAML text (commented, every key documented in docs/log-format.md).
std::string format_metadata(const LogMetadata& meta);
/// Writes it atomically.
void write_metadata(const std::string& path, const LogMetadata& meta);

}  // namespace quadnav::records
