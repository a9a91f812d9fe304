#pragma once
// A PX4 flight log as a quadnav log (docs/log-format.md, "Importing a PX4 ULog"): the IMU and
// magnetometer samples as sensors.csv rows (records::SensorSample), a downward distance sensor as
// the IR ranger Z1, PX4's own estimate (vehicle_attitude, vehicle_local_position) as reference.csv
// rows (records::ReferenceRow), and the log's metadata (records::LogMetadata) saying where each
// column came from, how its unit was converted and which PX4 time is t = 0.
//
// PX4's body frame is FRD and its earth frame NED, as quadnav's (docs/conventions.md): the axes
// are taken as they are. Units: gyro rad/s and accelerometer m/s^2 as PX4 logs them; the
// magnetometer from gauss to uT (1 G = 100 uT; the log's mag unit "uT", not normalised; a log of
// `quadnav export --ulog` naming another unit in px4::kMagUnitInfo: as it is, in it); ranges
// in m. Every PX4 timestamp is in microseconds since PX4 booted; t_s = (time - time_origin_us) / 1e6
// with time_origin_us the earliest sample imported.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/ulog/reader.hpp"

namespace quadnav::ulog {

/// Where the magnetometer comes from. kAuto: sensor_combined's magnetometer fields when the
/// topic has them (older PX4), else vehicle_magnetometer (calibrated, body frame), else sensor_mag
/// (the driver's, uncalibrated).
enum class MagTopic { kAuto, kSensorCombined, kVehicleMagnetometer, kSensorMag };

struct ImportOptions {
  MagTopic mag_topic{MagTopic::kAuto};
  std::uint8_t mag_instance{0};                    // multi_id of vehicle_magnetometer / sensor_mag
  std::optional<std::uint8_t> distance_instance;   // distance_sensor multi_id; default: the first downward one
};

/// One column group of the output and what became of its source's messages.
struct StreamCount {
  std::string role;        // "gyro", "accelerometer", "magnetometer", "ir_z1", "attitude", "position", "velocity"
  std::string topic;       // "sensor_combined", "sensor_mag[1]"
  std::string source;      // the fields and their conversion, for the metadata and the summary
  std::uint64_t messages{0};             // data messages of the topic
  std::uint64_t written{0};              // samples written
  std::uint64_t repeated{0};             // the same sample again (sensor_combined's magnetometer between readings)
  std::uint64_t time_not_increasing{0};  // a time before or at the stream's last: dropped
  std::uint64_t non_finite{0};           // NaN or Inf in a value
  std::uint64_t beyond_limit{0};         // beyond records::SensorValueLimits / kMaxReferenceValue, or outside the sensor's range
  std::uint64_t invalid{0};              // flagged invalid by PX4 (validity flags, an invalid relative time, not downward, not a unit quaternion)
  std::uint64_t rejected() const { return time_not_increasing + non_finite + beyond_limit + invalid; }
};

/// What the reader found in the file, for the summary.
struct LogCounts {
  std::uint8_t version{0};
  bool appended_data{false};
  std::uint64_t messages{0}, data_messages{0};
  std::uint64_t topics{0}, topics_with_data{0};      // subscriptions (topic instances)
  std::uint64_t dropouts{0}, dropout_ms{0};
  std::uint64_t strings{0}, sync_messages{0}, unknown_messages{0};
  std::uint64_t parameters{0}, default_parameters{0};
  std::vector<Truncation> truncations;
};

struct Import {
  std::string file;
  LogCounts log;
  std::vector<records::SensorSample> sensors;     // time-ordered, one row per time
  records::SensorColumns sensor_columns;
  std::vector<records::ReferenceRow> reference;   // time-ordered; empty: no PX4 estimate in the log
  records::ReferenceColumns reference_columns;
  records::LogMetadata meta;
  std::uint64_t time_origin_us{0};                // the PX4 time of t_s = 0
  std::vector<StreamCount> streams;               // in column order
  std::vector<std::string> unused_topics;         // "name" or "name[multi_id]" with data, not imported
  std::vector<std::string> notes;                 // what the import could not do, and why
};

/// The quadnav log of a parsed ULog. Throws io::InputError (naming the file and the topic or
/// option) when the log has no usable IMU (sensor_combined) or an asked-for topic or instance.
Import import_px4(const Log& log, const ImportOptions& options = {});

/// Writes DIR/sensors.csv, DIR/reference.csv (when there is a reference), DIR/meta.yaml and
/// DIR/import.json (the counts of every stream), each atomically; `dir` exists.
void write_import(const Import& imported, const std::string& dir);

/// "sensor_combined", "vehicle_magnetometer", "sensor_mag", "auto".
const char* mag_topic_name(MagTopic topic);

}  // namespace quadnav::ulog
