#pragma once
// sensors.csv and reference.csv/truth.csv as the filters read them (design "Files"). Faulty rows
// are skipped, counted and reported with their line; a file with nothing usable is an InputError.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/io/csv.hpp"

namespace quadnav::replay {

struct SensorRow {
  std::uint64_t time_us{0};
  std::size_t line{0};
  std::optional<Eigen::Vector3d> gyro_rad_s;
  std::optional<Eigen::Vector3d> acc_m_s2;
  std::optional<Eigen::Vector3d> mag;  // any unit
  std::array<std::optional<double>, 6> ir_m{};
};

struct SensorLog {
  std::string file;
  std::vector<SensorRow> rows;
  std::string mag_unit;                   // suffix of the mag_* columns ("norm", "uT", ...), "" if none
  std::array<bool, 6> ir_columns{};       // which ir_* columns the file has
  std::vector<io::SkippedRow> skipped;    // with the reason, in file order
  std::uint64_t skipped_unparsable{0};    // wrong field count, text, NaN/Inf
  std::uint64_t skipped_time{0};          // time missing, negative or not increasing
  std::uint64_t partial_groups{0};        // a sensor group with only some of its 3 cells: dropped
};

/// Reads a sensors.csv. Requires t_s and the gyro columns; throws io::InputError (file, line) when
/// they are missing or when no usable row remains.
SensorLog read_sensor_log(const std::string& path);
SensorLog parse_sensor_log(const io::CsvTable& table);

/// A reference (real data) or truth (simulation) row; every field optional.
struct ReferenceRow {
  std::uint64_t time_us{0};
  std::optional<Eigen::Vector3d> position_ned_m;
  std::optional<Eigen::Vector3d> velocity_body_m_s;
  std::optional<Eigen::Vector3d> euler_rad;
  std::optional<Eigen::Quaterniond> q_ned_body;
  std::optional<Eigen::Vector3d> gyro_bias_rad_s;
  std::optional<Eigen::Vector3d> acc_bias_m_s2;
  std::optional<bool> moving;  // BROAD: only moving rows are scored
};

struct ReferenceLog {
  std::string file;
  std::vector<ReferenceRow> rows;  // increasing time
  std::uint64_t skipped{0};
  /// The row at time_us within tolerance_us, or nullptr.
  const ReferenceRow* at(std::uint64_t time_us, std::uint64_t tolerance_us = 1000) const;
};

ReferenceLog read_reference_log(const std::string& path);

/// t_s -> integer microseconds (rounded). Precondition: 0 <= t_s <= 9e12 (the readers skip other rows).
std::uint64_t seconds_to_us(double t_s);

}  // namespace quadnav::replay
