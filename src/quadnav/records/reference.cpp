#include "quadnav/records/reference.hpp"

#include <algorithm>
#include <limits>

#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/table_groups.hpp"
#include "quadnav/records/tables.hpp"

namespace quadnav::records {
namespace {
constexpr double kEmpty = std::numeric_limits<double>::quiet_NaN();  // an empty cell
}  // namespace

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

ReferenceLog read_reference_log(const std::string& path) { return parse_reference_log(io::read_csv(path)); }

ReferenceLog parse_reference_log(const io::CsvTable& t) {
  const std::string& path = t.file;
  ReferenceLog log;
  log.file = path;
  log.skipped = t.skipped;
  const auto tcol = t.column("t_s");
  if (!tcol) throw io::InputError(path, 1, "t_s", "missing column");
  using detail::columns3;
  const auto pos = columns3(t, "x_m", "y_m", "z_m");
  const auto vel = columns3(t, "u_m_s", "v_m_s", "w_m_s");
  const auto eul = columns3(t, "phi_rad", "theta_rad", "psi_rad");
  const auto rate = columns3(t, "p_rad_s", "q_rad_s", "r_rad_s");
  const auto vned = columns3(t, "vn_m_s", "ve_m_s", "vd_m_s");
  const auto gb = columns3(t, "gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s");
  const auto ab = columns3(t, "acc_bias_x_m_s2", "acc_bias_y_m_s2", "acc_bias_z_m_s2");
  const auto qw = t.column("qw"), qx = t.column("qx"), qy = t.column("qy"), qz = t.column("qz");
  std::array<std::optional<std::size_t>, 4> omega{};
  for (std::size_t i = 0; i < 4; ++i) omega[i] = t.column("omega_" + std::to_string(i + 1) + "_rad_s");
  const auto moving = t.column("moving");
  std::uint64_t partial = 0;
  std::optional<std::uint64_t> last;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto& row = t.rows[k];
    const double ts = row[*tcol];
    if (const char* bad = detail::bad_time(ts, last)) {
      log.skipped.push_back({t.row_lines[k], bad});
      continue;
    }
    std::optional<std::size_t> beyond;
    for (const auto* cols : {&pos, &vel, &eul, &rate, &vned, &gb, &ab}) {
      if (!beyond) beyond = detail::beyond_limit(row, *cols, kMaxReferenceValue);
    }
    if (!beyond) beyond = detail::beyond_limit(row, std::array{qw, qx, qy, qz}, kMaxReferenceValue);
    if (!beyond) beyond = detail::beyond_limit(row, omega, kMaxReferenceValue);
    if (beyond) {
      log.skipped.push_back({t.row_lines[k], detail::beyond_limit_reason(t, row, *beyond, kMaxReferenceValue)});
      continue;
    }
    ReferenceRow r;
    r.time_us = math::to_microseconds(ts);
    r.line = t.row_lines[k];
    r.position_ned_m = detail::group(row, pos, partial);
    r.velocity_body_m_s = detail::group(row, vel, partial);
    r.euler_rad = detail::group(row, eul, partial);
    r.rate_body_rad_s = detail::group(row, rate, partial);
    r.velocity_ned_m_s = detail::group(row, vned, partial);
    r.gyro_bias_rad_s = detail::group(row, gb, partial);
    r.acc_bias_m_s2 = detail::group(row, ab, partial);
    if (qw && qx && qy && qz && !std::isnan(row[*qw]) && !std::isnan(row[*qx]) && !std::isnan(row[*qy]) &&
        !std::isnan(row[*qz])) {
      r.q_ned_body = Eigen::Quaterniond(row[*qw], row[*qx], row[*qy], row[*qz]).normalized();
    } else if (r.euler_rad) {
      r.q_ned_body = math::quat_from_euler(*r.euler_rad);
    }
    if (std::all_of(omega.begin(), omega.end(), [&row](const auto& c) { return c && !std::isnan(row[*c]); })) {
      r.rotor_speed_rad_s = Eigen::Vector4d(row[*omega[0]], row[*omega[1]], row[*omega[2]], row[*omega[3]]);
    }
    if (moving && !std::isnan(row[*moving])) r.moving = row[*moving] != 0.0;
    last = r.time_us;
    log.rows.push_back(r);
  }
  std::sort(log.skipped.begin(), log.skipped.end(),
            [](const io::SkippedRow& a, const io::SkippedRow& b) { return a.line < b.line; });
  if (log.rows.empty()) throw io::InputError(path, 2, "", "no usable reference row");
  return log;
}

std::vector<std::string> ReferenceColumns::names() const {
  std::vector<std::string> c{"t_s"};
  if (position) c.insert(c.end(), {"x_m", "y_m", "z_m"});
  if (velocity_body) c.insert(c.end(), {"u_m_s", "v_m_s", "w_m_s"});
  if (euler) c.insert(c.end(), {"phi_rad", "theta_rad", "psi_rad"});
  if (rate_body) c.insert(c.end(), {"p_rad_s", "q_rad_s", "r_rad_s"});
  if (quaternion) c.insert(c.end(), {"qw", "qx", "qy", "qz"});
  if (velocity_ned) c.insert(c.end(), {"vn_m_s", "ve_m_s", "vd_m_s"});
  if (gyro_bias) c.insert(c.end(), {"gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"});
  if (acc_bias) c.insert(c.end(), {"acc_bias_x_m_s2", "acc_bias_y_m_s2", "acc_bias_z_m_s2"});
  if (rotor_speed) c.insert(c.end(), {"omega_1_rad_s", "omega_2_rad_s", "omega_3_rad_s", "omega_4_rad_s"});
  if (moving) c.emplace_back("moving");
  return c;
}

ReferenceCsvWriter::ReferenceCsvWriter(const std::string& path, const ReferenceColumns& columns)
    : columns_(columns), csv_(path, columns.names()) {
  cells_.reserve(csv_.columns().size());
}

void append_cells(const ReferenceRow& r, const ReferenceColumns& columns, std::vector<double>& out) {
  out.push_back(math::to_seconds(r.time_us));
  const auto add = [&out](bool column, const auto& v, int n) {
    if (!column) return;
    for (int i = 0; i < n; ++i) out.push_back(v ? (*v)(i) : kEmpty);
  };
  add(columns.position, r.position_ned_m, 3);
  add(columns.velocity_body, r.velocity_body_m_s, 3);
  add(columns.euler, r.euler_rad, 3);
  add(columns.rate_body, r.rate_body_rad_s, 3);
  if (columns.quaternion) {
    const auto& q = r.q_ned_body;
    for (const double v : {q ? q->w() : kEmpty, q ? q->x() : kEmpty, q ? q->y() : kEmpty, q ? q->z() : kEmpty}) {
      out.push_back(v);
    }
  }
  add(columns.velocity_ned, r.velocity_ned_m_s, 3);
  add(columns.gyro_bias, r.gyro_bias_rad_s, 3);
  add(columns.acc_bias, r.acc_bias_m_s2, 3);
  add(columns.rotor_speed, r.rotor_speed_rad_s, 4);
  if (columns.moving) out.push_back(r.moving ? (*r.moving ? 1.0 : 0.0) : kEmpty);
}

void ReferenceCsvWriter::write(const ReferenceRow& r) {
  cells_.clear();
  append_cells(r, columns_, cells_);
  csv_.row(cells_.data(), cells_.size());
}

}  // namespace quadnav::records
