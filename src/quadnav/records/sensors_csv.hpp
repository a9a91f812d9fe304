#pragma once
// sensors.csv (design "Files", docs/log-format.md): one row per time at which any sensor sampled,
// an empty cell where that sensor did not. The column schema, the reader (faulty rows skipped,
// counted and reported with their line) and the writer, for every program that reads or writes
// the file (simulate, calibrate, estimate, the importers).
//
//   t_s, gyro_{x,y,z}_rad_s, acc_{x,y,z}_m_s2, mag_{x,y,z}_<unit>, ir_{x1,x2,y1,y2,z1,z2}_m

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/sensor_sample.hpp"

namespace quadnav::records {

/// Which sensor groups a sensors.csv has (every group optional but t_s; the reader needs the gyro).
struct SensorColumns {
  bool gyro{true};
  bool acc{true};
  std::string mag_unit{"norm"};      // suffix of the mag_* columns; "" = no magnetometer
  std::array<bool, kIrCount> ir{};   // ir_<x1..z2>_m present
  /// Column names in schema order (t_s first).
  std::vector<std::string> names() const;
  friend bool operator==(const SensorColumns&, const SensorColumns&) = default;
};

/// The columns of a log with this metadata: gyro and accelerometer when they have a rate, the
/// magnetometer's unit, the IR sensors on the vehicle.
SensorColumns sensor_columns(const LogMetadata& meta);

/// The column name of IR sensor `sensor_index` (0..5): ir_x1_m ... ir_z2_m.
std::string ir_column(std::size_t sensor_index);

/// Largest magnitude of a value in a sensors.csv (docs/log-format.md, "Value limits"): far beyond
/// what any sensor of the kind reports, so that a row holding more is a broken row, not a
/// measurement. It is skipped with its line and counted (skipped_out_of_range), and the run goes
/// on; such a value never reaches a filter (a gyro cell of 1e308 overflowed the covariance).
struct SensorValueLimits {
  static constexpr double kGyro_rad_s = 1e3;  // 57 000 deg/s; MEMS gyros rail below 40 rad/s (IDG-300: 8.7)
  static constexpr double kAcc_m_s2 = 1e4;    // about 1000 g (ADXL330: 29.4 m/s^2)
  static constexpr double kMag = 1e6;         // any unit: normalised 1, about 50 uT, 16-bit counts
  static constexpr double kIr_m = 1e3;        // a range in metres (the Sharp sensors: 5.5 m)
};

struct SensorLog {
  std::string file;
  std::vector<SensorSample> rows;
  SensorColumns columns;                // what the file has (mag_unit "" if no mag columns)
  std::vector<io::SkippedRow> skipped;  // with the reason, in file order
  std::uint64_t skipped_unparsable{0};  // wrong field count, text, NaN/Inf
  std::uint64_t skipped_time{0};        // time missing, negative or not increasing
  std::uint64_t skipped_out_of_range{0};  // a value beyond SensorValueLimits
  std::uint64_t partial_groups{0};      // a sensor group with only some of its 3 cells: dropped
};

/// Reads a sensors.csv. Requires t_s and the gyro columns; throws io::InputError (file, line) when
/// they are missing or when no usable row remains.
SensorLog read_sensor_log(const std::string& path);
SensorLog parse_sensor_log(const io::CsvTable& table);

/// Writes sensors.csv atomically (nothing appears until commit()): the columns of `columns`, t_s
/// from the integer time, each value with the shortest text that reads back to the same double.
class SensorCsvWriter {
 public:
  SensorCsvWriter(const std::string& path, const SensorColumns& columns);
  void write(const SensorSample& sample);
  void commit() { csv_.commit(); }
  const SensorColumns& columns() const { return columns_; }

 private:
  SensorColumns columns_;
  io::CsvWriter csv_;
  std::vector<double> cells_;
};

}  // namespace quadnav::records
