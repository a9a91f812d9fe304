#include "quadnav/replay/sensor_log.hpp"

#include <algorithm>
#include <cmath>

#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::replay {
namespace {

constexpr const char* kIrNames[6] = {"x1", "x2", "y1", "y2", "z1", "z2"};

std::optional<std::size_t> col(const io::CsvTable& t, const std::string& name) { return t.column(name); }

// A 3-vector group: all three present -> value; none -> empty; some -> empty and counted.
std::optional<Eigen::Vector3d> group(const std::vector<double>& row, const std::array<std::optional<std::size_t>, 3>& c,
                                     std::uint64_t& partial) {
  if (!c[0] || !c[1] || !c[2]) return std::nullopt;
  const double a = row[*c[0]], b = row[*c[1]], d = row[*c[2]];
  const int present = !std::isnan(a) + !std::isnan(b) + !std::isnan(d);
  if (present == 3) return Eigen::Vector3d(a, b, d);
  if (present > 0) ++partial;
  return std::nullopt;
}

std::array<std::optional<std::size_t>, 3> cols3(const io::CsvTable& t, const std::string& a, const std::string& b,
                                                const std::string& c) {
  return {col(t, a), col(t, b), col(t, c)};
}

// Above this t_s * 1e6 leaves the range of llround (2^63 us); such a time is skipped, not wrapped.
constexpr double kMaxTime_s = 9.0e12;

}  // namespace

std::uint64_t seconds_to_us(double t_s) { return static_cast<std::uint64_t>(std::llround(t_s * 1e6)); }

SensorLog parse_sensor_log(const io::CsvTable& t) {
  SensorLog log;
  log.file = t.file;
  log.skipped = t.skipped;
  log.skipped_unparsable = t.skipped.size();
  const auto tcol = col(t, "t_s");
  if (!tcol) throw io::InputError(t.file, 1, "t_s", "missing column (sensors.csv needs t_s)");
  const auto gyro = cols3(t, "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s");
  if (!gyro[0] || !gyro[1] || !gyro[2]) {
    throw io::InputError(t.file, 1, "gyro_x_rad_s", "missing gyro columns gyro_{x,y,z}_rad_s");
  }
  const auto acc = cols3(t, "acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2");
  std::array<std::optional<std::size_t>, 3> mag{};
  for (const auto& name : t.columns) {
    if (name.rfind("mag_x_", 0) == 0) {
      log.mag_unit = name.substr(6);
      mag = cols3(t, name, "mag_y_" + log.mag_unit, "mag_z_" + log.mag_unit);
      if (!mag[1] || !mag[2]) throw io::InputError(t.file, 1, name, "mag_y/mag_z columns with the same unit missing");
    }
  }
  std::array<std::optional<std::size_t>, 6> ir{};
  for (int i = 0; i < 6; ++i) {
    ir[static_cast<std::size_t>(i)] = col(t, std::string("ir_") + kIrNames[i] + "_m");
    log.ir_columns[static_cast<std::size_t>(i)] = ir[static_cast<std::size_t>(i)].has_value();
  }
  std::optional<std::uint64_t> last_us;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto& row = t.rows[k];
    const double ts = row[*tcol];
    if (std::isnan(ts) || ts < 0.0 || ts > kMaxTime_s || (last_us && seconds_to_us(ts) <= *last_us)) {
      ++log.skipped_time;
      log.skipped.push_back({t.row_lines[k], std::isnan(ts)    ? "t_s missing"
                                             : ts < 0.0        ? "t_s negative"
                                             : ts > kMaxTime_s ? "t_s too large"
                                                               : "t_s not increasing"});
      continue;
    }
    SensorRow r;
    r.time_us = seconds_to_us(ts);
    r.line = t.row_lines[k];
    r.gyro_rad_s = group(row, gyro, log.partial_groups);
    r.acc_m_s2 = group(row, acc, log.partial_groups);
    r.mag = group(row, mag, log.partial_groups);
    for (int i = 0; i < 6; ++i) {
      const auto& c = ir[static_cast<std::size_t>(i)];
      if (c && !std::isnan(row[*c])) r.ir_m[static_cast<std::size_t>(i)] = row[*c];
    }
    last_us = r.time_us;
    log.rows.push_back(r);
  }
  std::sort(log.skipped.begin(), log.skipped.end(),
            [](const io::SkippedRow& a, const io::SkippedRow& b) { return a.line < b.line; });
  const bool any_gyro = std::any_of(log.rows.begin(), log.rows.end(), [](const SensorRow& r) { return r.gyro_rad_s.has_value(); });
  if (!any_gyro) {
    const std::size_t line = log.skipped.empty() ? 2 : log.skipped.front().line;
    throw io::InputError(t.file, line, "", "no usable sensor row (" + std::to_string(log.skipped.size()) +
                                               " rows skipped" +
                                               (log.skipped.empty() ? std::string() : ": " + log.skipped.front().reason) + ")");
  }
  return log;
}

SensorLog read_sensor_log(const std::string& path) { return parse_sensor_log(io::read_csv(path)); }

const ReferenceRow* ReferenceLog::at(std::uint64_t time_us, std::uint64_t tolerance_us) const {
  auto it = std::lower_bound(rows.begin(), rows.end(), time_us,
                             [](const ReferenceRow& r, std::uint64_t t) { return r.time_us < t; });
  const ReferenceRow* best = nullptr;
  std::uint64_t best_d = tolerance_us + 1;
  for (auto c : {it, it == rows.begin() ? it : it - 1}) {
    if (c == rows.end()) continue;
    const std::uint64_t d = c->time_us > time_us ? c->time_us - time_us : time_us - c->time_us;
    if (d < best_d) {
      best_d = d;
      best = &*c;
    }
  }
  return best;
}

ReferenceLog read_reference_log(const std::string& path) {
  const io::CsvTable t = io::read_csv(path);
  ReferenceLog log;
  log.file = path;
  log.skipped = t.skipped.size();
  const auto tcol = col(t, "t_s");
  if (!tcol) throw io::InputError(path, 1, "t_s", "missing column");
  const auto pos = cols3(t, "x_m", "y_m", "z_m");
  const auto vel = cols3(t, "u_m_s", "v_m_s", "w_m_s");
  const auto eul = cols3(t, "phi_rad", "theta_rad", "psi_rad");
  const auto gb = cols3(t, "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s");
  const auto ab = cols3(t, "acc_bias_x_m_s2", "acc_bias_y_m_s2", "acc_bias_z_m_s2");
  const auto qw = col(t, "qw"), qx = col(t, "qx"), qy = col(t, "qy"), qz = col(t, "qz");
  const auto moving = col(t, "moving");
  std::uint64_t partial = 0;
  std::optional<std::uint64_t> last;
  for (const auto& row : t.rows) {
    const double ts = row[*tcol];
    if (std::isnan(ts) || ts < 0.0 || ts > kMaxTime_s || (last && seconds_to_us(ts) <= *last)) {
      ++log.skipped;
      continue;
    }
    ReferenceRow r;
    r.time_us = seconds_to_us(ts);
    r.position_ned_m = group(row, pos, partial);
    r.velocity_body_m_s = group(row, vel, partial);
    r.euler_rad = group(row, eul, partial);
    r.gyro_bias_rad_s = group(row, gb, partial);
    r.acc_bias_m_s2 = group(row, ab, partial);
    if (qw && qx && qy && qz && !std::isnan(row[*qw]) && !std::isnan(row[*qx]) && !std::isnan(row[*qy]) &&
        !std::isnan(row[*qz])) {
      r.q_ned_body = Eigen::Quaterniond(row[*qw], row[*qx], row[*qy], row[*qz]).normalized();
    } else if (r.euler_rad) {
      r.q_ned_body = math::quat_from_euler(*r.euler_rad);
    }
    if (moving && !std::isnan(row[*moving])) r.moving = row[*moving] != 0.0;
    last = r.time_us;
    log.rows.push_back(r);
  }
  if (log.rows.empty()) throw io::InputError(path, 2, "", "no usable reference row");
  return log;
}

}  // namespace quadnav::replay
