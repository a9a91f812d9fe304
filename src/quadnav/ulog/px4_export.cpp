#include "quadnav/ulog/px4_export.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <span>
#include <tuple>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/records/tables.hpp"
#include "quadnav/ulog/px4_topics.hpp"
#include "quadnav/ulog/writer.hpp"

namespace quadnav::ulog {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using F = FieldSpec;

// The rows of one topic instance before they are interleaved by time.
struct TopicRows {
  std::string topic;
  std::uint8_t multi_id{0};
  std::string source;
  std::size_t width{0};
  std::vector<std::uint64_t> time_us;  // the run's time
  std::vector<double> values;          // width values a row

  double* add(std::uint64_t t) {
    time_us.push_back(t);
    values.resize(values.size() + width, kNaN);
    return values.data() + values.size() - width;
  }
};

void put3(double* v, const Eigen::Vector3d& x) {
  for (int k = 0; k < 3; ++k) v[k] = x(k);
}
// PX4's quaternion order: w, x, y, z.
void put_quaternion(double* v, const Eigen::Quaterniond& q) {
  v[0] = q.w();
  v[1] = q.x();
  v[2] = q.y();
  v[3] = q.z();
}

// The formats, as PX4 defines the topics (msg/*.msg; uint64 timestamp first, added by the writer).
// Fields PX4 has and a quadnav run does not know are left out rather than filled with inventions.
const std::vector<F> kSensorCombined = {{BaseType::kFloat, "gyro_rad", 3},
                                        {BaseType::kUint32, "gyro_integral_dt"},
                                        {BaseType::kInt32, "accelerometer_timestamp_relative"},
                                        {BaseType::kFloat, "accelerometer_m_s2", 3},
                                        {BaseType::kUint32, "accelerometer_integral_dt"}};
const std::vector<F> kVehicleMagnetometer = {{BaseType::kUint64, "timestamp_sample"},
                                             {BaseType::kFloat, "magnetometer_ga", 3}};
const std::vector<F> kDistanceSensor = {{BaseType::kFloat, "min_distance"},  {BaseType::kFloat, "max_distance"},
                                        {BaseType::kFloat, "current_distance"}, {BaseType::kFloat, "variance"},
                                        {BaseType::kInt8, "signal_quality"},   {BaseType::kUint8, "type"},
                                        {BaseType::kUint8, "orientation"}};
const std::vector<F> kVehicleAttitude = {{BaseType::kUint64, "timestamp_sample"}, {BaseType::kFloat, "q", 4}};
const std::vector<F> kVehicleLocalPosition = {
    {BaseType::kUint64, "timestamp_sample"}, {BaseType::kBool, "xy_valid"},  {BaseType::kBool, "z_valid"},
    {BaseType::kBool, "v_xy_valid"},         {BaseType::kBool, "v_z_valid"}, {BaseType::kFloat, "x"},
    {BaseType::kFloat, "y"},                 {BaseType::kFloat, "z"},        {BaseType::kFloat, "vx"},
    {BaseType::kFloat, "vy"},                {BaseType::kFloat, "vz"},       {BaseType::kFloat, "heading"},
    {BaseType::kFloat, "eph"},               {BaseType::kFloat, "epv"}};
const std::vector<F> kActuatorOutputs = {{BaseType::kUint32, "noutputs"}, {BaseType::kFloat, "output", 16}};
const std::vector<F> kAttitudeSetpoint = {
    {BaseType::kFloat, "roll_body"}, {BaseType::kFloat, "pitch_body"}, {BaseType::kFloat, "yaw_body"}, {BaseType::kFloat, "q_d", 4}};
const std::vector<F> kLocalPositionSetpoint = {
    {BaseType::kFloat, "x"}, {BaseType::kFloat, "y"}, {BaseType::kFloat, "z"}, {BaseType::kFloat, "yaw"}};

// sensor_combined's *_integral_dt [us, uint32_t]: the interval since the sensor's last sample,
// held at the type's largest for a gap of more than 71 minutes.
double integral_dt(std::uint64_t dt_us) {
  return static_cast<double>(std::min<std::uint64_t>(dt_us, std::numeric_limits<std::uint32_t>::max()));
}

// PX4's time of the run's t_s 0 [us]: the metadata's source.time_origin_us, else the default.
std::uint64_t time_origin(const ExportSources& s) {
  return s.meta && s.meta->source.time_origin_us && *s.meta->source.time_origin_us > 0 ? *s.meta->source.time_origin_us
                                                                                       : kDefaultTimeOrigin_us;
}

class Exporter {
 public:
  explicit Exporter(const ExportSources& s) : src_(s), origin_(time_origin(s)) {}

  Export run() {
    if (!src_.sensors.empty()) sensors();
    if (!src_.estimate.empty()) estimate();
    if (!src_.truth.empty()) truth();
    if (!src_.commands.empty()) commands();
    return write();
  }

 private:
  TopicRows& topic(const std::string& name, const std::vector<F>& fields, std::string source, std::uint8_t multi_id = 0) {
    if (!formats_.contains(name)) formats_.emplace(name, fields);
    rows_.push_back(TopicRows{name, multi_id, std::move(source), field_values(fields), {}, {}});
    return rows_.back();
  }

  void sensors() {
    const records::SensorLog log = records::read_sensor_log(src_.sensors);
    const records::SensorColumns& c = log.columns;
    const std::string& f = src_.sensors;
    if (c.gyro || c.acc) {
      TopicRows& t = topic("sensor_combined", kSensorCombined,
                           f + ": gyro_*_rad_s -> gyro_rad [rad/s], acc_*_m_s2 -> accelerometer_m_s2 [m/s^2]");
      std::optional<std::uint64_t> last_gyro, last_acc;
      for (const records::SensorSample& r : log.rows) {
        if (!r.gyro_rad_s && !r.acc_m_s2) continue;
        double* v = t.add(r.time_us);
        // The gyro's time is the message's timestamp; the accelerometer's is timestamp +
        // accelerometer_timestamp_relative (0: the same sample time; invalid: no sample).
        if (r.gyro_rad_s) put3(v, *r.gyro_rad_s);
        v[3] = r.gyro_rad_s && last_gyro ? integral_dt(r.time_us - *last_gyro) : 0.0;
        v[4] = r.acc_m_s2 ? 0.0 : static_cast<double>(px4::kRelativeTimestampInvalid);
        if (r.acc_m_s2) put3(v + 5, *r.acc_m_s2);
        v[8] = r.acc_m_s2 && last_acc ? integral_dt(r.time_us - *last_acc) : 0.0;
        if (r.gyro_rad_s) last_gyro = r.time_us;
        if (r.acc_m_s2) last_acc = r.time_us;
      }
    }
    if (!c.mag_unit.empty()) {
      // The import multiplies magnetometer_ga by 100 into uT; a log in uT is divided by it here.
      // Another unit (normalised, counts) is written as it is and named in the info
      // px4::kMagUnitInfo, which the import reads back.
      mag_unit_ = c.mag_unit;
      const double scale = c.mag_unit == "uT" ? 1.0 / px4::kMicroteslaPerGauss : 1.0;
      TopicRows& t = topic("vehicle_magnetometer", kVehicleMagnetometer,
                           f + ": mag_*_" + c.mag_unit + (scale != 1.0 ? " / 100 -> magnetometer_ga [gauss]" : " -> magnetometer_ga (unit " + c.mag_unit + ")"));
      for (const records::SensorSample& r : log.rows) {
        if (!r.mag) continue;
        double* v = t.add(r.time_us);
        v[0] = sample_time(r.time_us);
        put3(v + 1, *r.mag * scale);
      }
    }
    std::uint8_t instance = 0;
    for (std::size_t k = 0; k < c.ir.size(); ++k) {
      if (!c.ir[k]) continue;
      const auto sensor = static_cast<math::IrSensor>(k);
      const std::optional<records::IrSensorMetadata> m = src_.meta ? src_.meta->ir[k] : std::nullopt;
      TopicRows& t = topic("distance_sensor", kDistanceSensor,
                           f + ": " + records::ir_column(k) + " -> current_distance [m], orientation " +
                               std::to_string(px4::distance_orientation(sensor)),
                           instance++);
      for (const records::SensorSample& r : log.rows) {
        if (!r.ir_m[k]) continue;
        double* v = t.add(r.time_us);
        v[0] = m ? m->min_range_m : 0.0;
        v[1] = m ? m->max_range_m : records::SensorValueLimits::kIr_m;
        v[2] = *r.ir_m[k];
        v[3] = m && m->noise_sigma_m ? *m->noise_sigma_m * *m->noise_sigma_m : 0.0;
        v[4] = px4::kSignalQualityUnknown;
        v[5] = px4::kDistanceSensorInfrared;
        v[6] = px4::distance_orientation(sensor);
      }
    }
  }

  // vehicle_attitude and vehicle_local_position (or their _groundtruth twins) from the poses of a
  // reference log read as `table`; with `quality`, the position's validity from estimate.csv's
  // <group>_valid columns and eph/epv from the position's sigma where the table has them.
  void pose_topics(const io::CsvTable& table, const std::string& suffix, bool quality) {
    const records::ReferenceLog log = records::parse_reference_log(table);
    const std::string& file = table.file;
    const auto col = [&](const char* name) { return quality ? table.column(name) : std::nullopt; };
    const auto pos_valid = col("position_valid"), vel_valid = col("velocity_valid");
    const auto sx = col("sigma_x_m"), sy = col("sigma_y_m"), sz = col("sigma_z_m");
    // The table's row of a log row: the log keeps some of the table's rows, in their order.
    std::size_t cursor = 0;
    const auto table_row = [&](const records::ReferenceRow& r) -> const std::vector<double>& {
      while (table.row_lines[cursor] != r.line) ++cursor;
      return table.rows[cursor];
    };
    const auto cell = [](const std::vector<double>& row, const std::optional<std::size_t>& c) {
      return c ? row[*c] : kNaN;
    };
    const bool has_q = std::any_of(log.rows.begin(), log.rows.end(), [](const auto& r) { return r.q_ned_body.has_value(); });
    const bool has_p = std::any_of(log.rows.begin(), log.rows.end(), [](const auto& r) { return r.position_ned_m.has_value(); });
    if (has_q) {
      TopicRows& t = topic("vehicle_attitude" + suffix, kVehicleAttitude,
                           file + ": the attitude (qw..qz, else phi/theta/psi) -> q (w, x, y, z; q_ned_body)");
      for (const records::ReferenceRow& r : log.rows) {
        if (!r.q_ned_body) continue;
        double* v = t.add(r.time_us);
        v[0] = sample_time(r.time_us);
        put_quaternion(v + 1, *r.q_ned_body);
      }
    }
    if (!has_p) return;
    TopicRows& t = topic("vehicle_local_position" + suffix, kVehicleLocalPosition,
                         file + ": x_m..z_m -> x,y,z [m, NED]; vn..vd or R_ned_body (u,v,w) -> vx,vy,vz [m/s, NED]" +
                             (pos_valid ? "; position_valid, velocity_valid -> the validity flags" : ""));
    for (const records::ReferenceRow& r : log.rows) {
      if (!r.position_ned_m) continue;
      std::optional<Eigen::Vector3d> vel = r.velocity_ned_m_s;
      if (!vel && r.velocity_body_m_s && r.q_ned_body) vel = *r.q_ned_body * *r.velocity_body_m_s;
      const std::vector<double>& row = table_row(r);
      const double pv = cell(row, pos_valid), vv = cell(row, vel_valid);
      double* v = t.add(r.time_us);
      v[0] = sample_time(r.time_us);
      // Valid unless the flag is 0: an absent column or empty cell (NaN, and NaN != 0) counts as valid.
      v[1] = v[2] = static_cast<double>(pv != 0.0);
      v[3] = v[4] = static_cast<double>(vel && vv != 0.0);
      put3(v + 5, *r.position_ned_m);
      if (vel) put3(v + 8, *vel);
      if (r.q_ned_body) v[11] = math::euler_from_quat(*r.q_ned_body)(2);
      // PX4's eph is the standard deviation of the horizontal position, sqrt(P_xx + P_yy); epv P_zz's.
      v[12] = std::hypot(cell(row, sx), cell(row, sy));
      v[13] = cell(row, sz);
    }
  }

  // Every column of a CSV file but t_s as a float field of topic `name`.
  void table_topic(const std::string& name, const io::CsvTable& table) {
    const std::optional<std::size_t> tc = table.column("t_s");
    if (!tc) throw io::InputError(table.file, 1, "t_s", "no t_s column");
    std::vector<F> fields;
    std::vector<std::size_t> cols;
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      if (c == *tc) continue;
      const std::string& n = table.columns[c];
      if (!is_identifier(n) || n == "timestamp" || n.starts_with("_padding")) {
        throw io::InputError(table.file, 1, n, "column name '" + n + "' cannot be a ULog field name (a C identifier)");
      }
      fields.push_back({BaseType::kFloat, n});
      cols.push_back(c);
    }
    TopicRows& t = topic(name, fields, table.file + ": every column but t_s, as float");
    for (std::size_t i = 0; i < table.rows.size(); ++i) {
      const double ts = table.rows[i][*tc];
      if (!(ts >= 0.0 && ts <= math::kMaxTime_s)) {
        throw io::InputError(table.file, table.row_lines[i], "t_s", "t_s " + io::format_double(ts) + " is not a time");
      }
      double* v = t.add(math::to_microseconds(ts));
      for (std::size_t k = 0; k < cols.size(); ++k) v[k] = table.rows[i][cols[k]];
    }
  }

  void estimate() {
    const io::CsvTable table = io::read_csv(src_.estimate);
    pose_topics(table, "", /*quality=*/true);
    table_topic("quadnav_estimate", table);
  }

  void truth() {
    const io::CsvTable table = io::read_csv(src_.truth);
    pose_topics(table, "_groundtruth", /*quality=*/false);
    table_topic("quadnav_truth", table);
  }

  void commands() {
    const io::CsvTable table = io::read_csv(src_.commands);
    table_topic("quadnav_commands", table);  // checks t_s of every row
    const std::size_t tc = *table.column("t_s");
    const CommandColumns& cc = src_.command_columns;
    // A PX4 topic from some of the columns, when the file has them all.
    const auto from_columns = [&](const char* name, const std::vector<F>& fields, const std::vector<std::string>& names,
                                  const std::string& source, const auto& fill) {
      std::vector<std::size_t> c;
      for (const std::string& n : names) {
        if (const auto i = table.column(n)) c.push_back(*i);
      }
      if (c.empty() || c.size() != names.size()) return;
      TopicRows& t = topic(name, fields, src_.commands + ": " + source);
      for (const auto& row : table.rows) fill(t.add(math::to_microseconds(row[tc])), row, c);
    };
    from_columns("actuator_outputs", kActuatorOutputs, cc.motors, "omega_cmd_1..4 -> output[0..] [rad/s, the commanded rotor speed]",
                 [](double* v, const std::vector<double>& row, const std::vector<std::size_t>& c) {
                   v[0] = static_cast<double>(c.size());
                   for (std::size_t k = 0; k < c.size() && k < 16; ++k) v[1 + k] = row[c[k]];
                 });
    from_columns("vehicle_local_position_setpoint", kLocalPositionSetpoint, cc.position_setpoint,
                 "x_d, y_d, z_d [m, NED], psi_d [rad] -> x, y, z, yaw",
                 [](double* v, const std::vector<double>& row, const std::vector<std::size_t>& c) {
                   for (std::size_t k = 0; k < 4; ++k) v[k] = row[c[k]];
                 });
    from_columns("vehicle_attitude_setpoint", kAttitudeSetpoint, cc.attitude_setpoint,
                 "phi_d, theta_d, psi_d [rad] -> roll_body, pitch_body, yaw_body, q_d (w, x, y, z)",
                 [](double* v, const std::vector<double>& row, const std::vector<std::size_t>& c) {
                   for (std::size_t k = 0; k < 3; ++k) v[k] = row[c[k]];
                   const Eigen::Vector3d e(v[0], v[1], v[2]);
                   if (e.allFinite()) put_quaternion(v + 3, math::quat_from_euler(e));  // (3-5) as q_ned_body
                 });
  }

  // A timestamp_sample field: the run's time `t` in PX4's.
  double sample_time(std::uint64_t t) const { return static_cast<double>(t + origin_); }

  Export write() {
    if (rows_.empty()) throw io::InputError(src_.description, 0, "dir", "nothing to export");
    Export out;
    out.time_origin_us = origin_;
    Writer w(origin_);
    for (const auto& [name, fields] : formats_) w.define(name, fields);
    // What Flight Review shows in its header (sys_name, ver_hw, ver_sw) and the vehicle type it
    // names (MAV_TYPE); the rest says what the log is.
    w.info("sys_name", "quadnav");
    const std::string hw = src_.meta && !src_.meta->source.tool.empty() ? src_.meta->source.tool : "quadnav";
    w.info("ver_hw", hw);
    w.info("ver_sw", src_.software);
    w.info_int32("time_ref_utc", 0);
    w.info("quadnav_source", src_.description);
    w.info("quadnav_frames", "earth NED (the room frame), body FRD, as PX4; quaternions w, x, y, z of q_ned_body");
    if (!mag_unit_.empty() && mag_unit_ != "uT") w.info(px4::kMagUnitInfo, mag_unit_);
    if (!src_.verdict.empty()) w.info("quadnav_verdict", src_.verdict);
    if (src_.meta && src_.meta->room) {
      const math::Room& r = *src_.meta->room;
      w.info("quadnav_room", io::format_double(r.x_room_m) + " x " + io::format_double(r.y_room_m) + " x " +
                                 io::format_double(r.z_room_m) + " m, psi_room " + io::format_double(r.psi_room_rad) + " rad");
    }
    w.parameter("MAV_TYPE", px4::kMavTypeQuadrotor);
    std::vector<std::uint16_t> ids;
    for (const TopicRows& t : rows_) {
      ids.push_back(w.subscribe(t.topic, t.multi_id));
      out.topics.push_back({t.topic, t.multi_id, t.time_us.size(), t.source});
    }
    w.log('6', origin_, "quadnav export --ulog of " + src_.description);
    // Data in time order across the topics, as a logger writes them (ties: subscription order).
    std::vector<std::tuple<std::uint64_t, std::size_t, std::size_t>> order;
    for (std::size_t k = 0; k < rows_.size(); ++k) {
      for (std::size_t i = 0; i < rows_[k].time_us.size(); ++i) order.emplace_back(rows_[k].time_us[i], k, i);
    }
    std::sort(order.begin(), order.end());
    for (const auto& [t, k, i] : order) {
      const TopicRows& r = rows_[k];
      w.data(ids[k], t + origin_, std::span<const double>(r.values.data() + i * r.width, r.width));
    }
    out.bytes = w.bytes();
    return out;
  }

  const ExportSources& src_;
  const std::uint64_t origin_;  // time_origin(src_)
  std::map<std::string, std::vector<F>> formats_;
  std::deque<TopicRows> rows_;  // a deque: the rows handed out stay where they are
  std::string mag_unit_;
};

}  // namespace

Export export_px4(const ExportSources& sources) { return Exporter(sources).run(); }

}  // namespace quadnav::ulog
