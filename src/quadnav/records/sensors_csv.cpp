#include "quadnav/records/sensors_csv.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadnav/io/error.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/table_groups.hpp"
#include "quadnav/records/tables.hpp"

namespace quadnav::records {
namespace {
constexpr double kEmpty = std::numeric_limits<double>::quiet_NaN();  // an empty cell
}  // namespace

std::string ir_column_stem(std::size_t sensor_index) {
  std::string s(math::ir_sensor_name(static_cast<math::IrSensor>(sensor_index)));
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');  // "X1" -> "x1"
  }
  return s;
}

std::string ir_column(std::size_t sensor_index) { return "ir_" + ir_column_stem(sensor_index) + "_m"; }

std::vector<std::string> SensorColumns::names() const {
  std::vector<std::string> c{"t_s"};
  if (gyro) c.insert(c.end(), {"gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"});
  if (acc) c.insert(c.end(), {"acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"});
  if (!mag_unit.empty()) {
    for (const char* axis : {"x", "y", "z"}) c.push_back(std::string("mag_") + axis + "_" + mag_unit);
  }
  for (std::size_t i = 0; i < kIrCount; ++i) {
    if (ir[i]) c.push_back(ir_column(i));
  }
  return c;
}

SensorColumns sensor_columns(const LogMetadata& meta) {
  SensorColumns c;
  c.gyro = meta.gyro.rate_hz.has_value();
  c.acc = meta.accelerometer.rate_hz.has_value();
  c.mag_unit = meta.magnetometer ? meta.magnetometer->unit : std::string();
  for (std::size_t i = 0; i < kIrCount; ++i) c.ir[i] = meta.ir[i].has_value();
  return c;
}

SensorLog parse_sensor_log(const io::CsvTable& t) {
  SensorLog log;
  log.file = t.file;
  log.skipped = t.skipped;
  log.skipped_unparsable = t.skipped.size();
  const auto tcol = t.column("t_s");
  if (!tcol) throw io::InputError(t.file, 1, "t_s", "missing column (sensors.csv needs t_s)");
  const auto gyro = detail::columns3(t, "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s");
  if (!gyro[0] || !gyro[1] || !gyro[2]) {
    throw io::InputError(t.file, 1, "gyro_x_rad_s", "missing gyro columns gyro_{x,y,z}_rad_s");
  }
  const auto acc = detail::columns3(t, "acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2");
  log.columns.gyro = true;
  log.columns.acc = acc[0] && acc[1] && acc[2];
  log.columns.mag_unit.clear();
  std::array<std::optional<std::size_t>, 3> mag{};
  for (const auto& name : t.columns) {
    if (name.rfind("mag_x_", 0) == 0) {
      log.columns.mag_unit = name.substr(6);
      mag = detail::columns3(t, name, "mag_y_" + log.columns.mag_unit, "mag_z_" + log.columns.mag_unit);
      if (!mag[1] || !mag[2]) throw io::InputError(t.file, 1, name, "mag_y/mag_z columns with the same unit missing");
    }
  }
  std::array<std::optional<std::size_t>, kIrCount> ir{};
  for (std::size_t i = 0; i < kIrCount; ++i) {
    ir[i] = t.column(ir_column(i));
    log.columns.ir[i] = ir[i].has_value();
  }
  std::optional<std::uint64_t> last_us;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto& row = t.rows[k];
    const double ts = row[*tcol];
    const char* bad_time = detail::bad_time(ts, last_us);
    if (bad_time != nullptr) {
      ++log.skipped_time;
      log.skipped.push_back({t.row_lines[k], bad_time});
      continue;
    }
    std::optional<std::size_t> beyond = detail::beyond_limit(row, gyro, SensorValueLimits::kGyro_rad_s);
    double limit = SensorValueLimits::kGyro_rad_s;
    const auto check = [&](const auto& cols, double lim) {
      if (!beyond && (beyond = detail::beyond_limit(row, cols, lim))) limit = lim;
    };
    check(acc, SensorValueLimits::kAcc_m_s2);
    check(mag, SensorValueLimits::kMag);
    check(ir, SensorValueLimits::kIr_m);
    if (beyond) {
      ++log.skipped_out_of_range;
      log.skipped.push_back({t.row_lines[k], detail::beyond_limit_reason(t, row, *beyond, limit)});
      continue;
    }
    SensorSample r;
    r.time_us = math::to_microseconds(ts);
    r.line = t.row_lines[k];
    r.gyro_rad_s = detail::group(row, gyro, log.partial_groups);
    r.acc_m_s2 = detail::group(row, acc, log.partial_groups);
    r.mag = detail::group(row, mag, log.partial_groups);
    for (std::size_t i = 0; i < kIrCount; ++i) {
      if (ir[i] && !std::isnan(row[*ir[i]])) r.ir_m[i] = row[*ir[i]];
    }
    last_us = r.time_us;
    log.rows.push_back(r);
  }
  std::sort(log.skipped.begin(), log.skipped.end(),
            [](const io::SkippedRow& a, const io::SkippedRow& b) { return a.line < b.line; });
  const bool any_gyro =
      std::any_of(log.rows.begin(), log.rows.end(), [](const SensorSample& r) { return r.gyro_rad_s.has_value(); });
  if (!any_gyro) {
    const std::size_t line = log.skipped.empty() ? 2 : log.skipped.front().line;
    throw io::InputError(t.file, line, "",
                         "no usable sensor row (" + std::to_string(log.skipped.size()) + " rows skipped" +
                             (log.skipped.empty() ? std::string() : ": " + log.skipped.front().reason) + ")");
  }
  return log;
}

SensorLog read_sensor_log(const std::string& path) { return parse_sensor_log(io::read_csv(path)); }

SensorCsvWriter::SensorCsvWriter(const std::string& path, const SensorColumns& columns)
    : columns_(columns), csv_(path, columns.names()) {
  cells_.reserve(csv_.columns().size());
}

void append_cells(const SensorSample& s, const SensorColumns& columns, std::vector<double>& out) {
  out.push_back(math::to_seconds(s.time_us));
  const auto add3 = [&out](const std::optional<Eigen::Vector3d>& v) {
    for (int i = 0; i < 3; ++i) out.push_back(v ? (*v)(i) : kEmpty);
  };
  if (columns.gyro) add3(s.gyro_rad_s);
  if (columns.acc) add3(s.acc_m_s2);
  if (!columns.mag_unit.empty()) add3(s.mag);
  for (std::size_t i = 0; i < kIrCount; ++i) {
    if (columns.ir[i]) out.push_back(s.ir_m[i] ? *s.ir_m[i] : kEmpty);
  }
}

void SensorCsvWriter::write(const SensorSample& s) {
  cells_.clear();
  append_cells(s, columns_, cells_);
  // Every producer (the simulator, calibrate) keeps its values finite: an infinite cell is a bug.
  QUADNAV_DEMAND(std::none_of(cells_.begin(), cells_.end(), [](double v) { return std::isinf(v); }),
                 "sensors.csv: an infinite value at t = " + io::format_double(cells_.front()) + " s");
  csv_.row(cells_.data(), cells_.size());
}

}  // namespace quadnav::records
