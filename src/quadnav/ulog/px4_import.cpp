#include "quadnav/ulog/px4_import.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/ulog/px4_topics.hpp"

namespace quadnav::ulog {
namespace {

// PX4's units and enumerations, shared with the export (px4_topics.hpp).
using px4::kMicroteslaPerGauss;
using px4::kRelativeTimestampInvalid;
constexpr double kRotationDownwardFacing = px4::kRotationDownwardFacing;  // distance_sensor.orientation
constexpr double kUnitQuaternionTolerance = 1e-3;  // |q| - 1 beyond this: not an attitude
constexpr std::size_t kZ1 = static_cast<std::size_t>(math::IrSensor::kZ1);

using SensorRows = std::map<std::uint64_t, records::SensorSample>;
using ReferenceRows = std::map<std::uint64_t, records::ReferenceRow>;

std::string instance_name(const Subscription& s) {
  return s.multi_id == 0 ? s.name : s.name + "[" + std::to_string(s.multi_id) + "]";
}

// A field the import needs (an array of at least `count` when count > 1), else an InputError.
const Field& need_field(const Log& log, const Subscription& s, const std::string& name, std::uint32_t count = 1) {
  const Field* f = s.layout.find(name);
  if (f == nullptr || f->count < count || f->type == BaseType::kChar) {
    throw io::InputError(log.file, 0, instance_name(s),
                         "topic '" + s.name + "' has no numeric field '" + name + "'" +
                             (count > 1 ? "[" + std::to_string(count) + "]" : std::string()) +
                             " (its format, byte " + std::to_string(s.offset) + ")");
  }
  return *f;
}

// sensor_combined's relative time of its accelerometer or magnetometer (int32_t us), if it has one.
const Field* relative_time(const Subscription& s, const char* name) {
  const Field* f = s.layout.find(name);
  return f != nullptr && f->type == BaseType::kInt32 && !f->array ? f : nullptr;
}

// The time of a message: timestamp_sample when the topic has it and it is set (the sensor's own
// sample time; timestamp is when the message was published), else timestamp; plus a relative
// time in us when the value has one (sensor_combined's accelerometer and magnetometer).
struct TimeOf {
  const Field* sample{nullptr};
  const Field* relative{nullptr};

  explicit TimeOf(const Subscription& s, const Field* relative_field = nullptr)
      : sample(s.layout.find("timestamp_sample")), relative(relative_field) {}

  std::optional<std::uint64_t> at(std::span<const std::uint8_t> data, std::uint64_t message_time) const {
    std::uint64_t t = message_time;
    if (sample != nullptr) {
      if (const auto ts = read_unsigned(data, *sample); ts && *ts != 0) t = *ts;
    }
    if (relative != nullptr) {  // an int32_t (relative_time)
      const auto r = static_cast<std::int64_t>(read_number(data, *relative));
      if (r == kRelativeTimestampInvalid) return std::nullopt;
      const auto magnitude = static_cast<std::uint64_t>(r < 0 ? -r : r);
      if (r < 0 && magnitude > t) return std::nullopt;
      t = r < 0 ? t - magnitude : t + magnitude;
    }
    if (t == 0) return std::nullopt;
    return t;
  }
};

// " at its timestamp_sample" or " at its timestamp": the time TimeOf takes, for the metadata.
std::string at_time(const Subscription& s) {
  return s.layout.find("timestamp_sample") != nullptr ? " at its timestamp_sample" : " at its timestamp";
}

// One value of a message: element `element` of `field`.
struct Component {
  const Field* field;
  std::uint32_t element;
};

// The checks of every stream's samples, each counted in its StreamCount: PX4's own validity (by
// the caller), a time after the stream's last (the same time again: the sample repeated), finite
// values within the column's limit.
class Gate {
 public:
  explicit Gate(StreamCount& c) : c_(c) {}

  void invalid() { ++c_.invalid; }

  template <int N>
  bool pass(std::optional<std::uint64_t> t, const Eigen::Matrix<double, N, 1>& v, double limit) {
    if (!t) {
      ++c_.invalid;
      return false;
    }
    if (!times_.empty() && *t <= times_.back()) {
      ++(*t == times_.back() ? c_.repeated : c_.time_not_increasing);
      return false;
    }
    if (!v.allFinite()) {
      ++c_.non_finite;
      return false;
    }
    if (v.cwiseAbs().maxCoeff() > limit) {
      ++c_.beyond_limit;
      return false;
    }
    times_.push_back(*t);
    ++c_.written;
    return true;
  }

  /// The median interval's rate [Hz] (inside the metadata's range of a rate), if two samples passed.
  std::optional<double> rate_hz() const {
    if (times_.size() < 2) return std::nullopt;
    std::vector<std::uint64_t> dt(times_.size() - 1);
    for (std::size_t k = 1; k < times_.size(); ++k) dt[k - 1] = times_[k] - times_[k - 1];
    const auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
    std::nth_element(dt.begin(), mid, dt.end());
    return std::clamp(math::kMicrosecondsPerSecond / static_cast<double>(*mid), io::limits::kMinRate_hz, io::limits::kMaxRate_hz);
  }

 private:
  StreamCount& c_;
  std::vector<std::uint64_t> times_;
};

Eigen::Vector3d triad_value(std::span<const std::uint8_t> d, const std::array<Component, 3>& c, double scale) {
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v(k) = read_number(d, *c[k].field, c[k].element) * scale;
  return v;
}

std::array<Component, 3> array_components(const Field& f) { return {{{&f, 0}, {&f, 1}, {&f, 2}}}; }

class Importer {
 public:
  Importer(const Log& log, const ImportOptions& options) : log_(log), options_(options) {
    out_.file = log.file;
    LogCounts& c = out_.log;
    c.version = log.version;
    c.appended_data = log.appended_offsets[0] != 0 && (log.incompat_flags[0] & 1) != 0;
    c.messages = log.messages;
    c.data_messages = log.data_messages;
    c.topics = log.subscriptions.size();
    c.topics_with_data = static_cast<std::uint64_t>(std::count_if(
        log.subscriptions.begin(), log.subscriptions.end(), [](const Subscription& s) { return s.size() > 0; }));
    c.dropouts = log.dropouts.size();
    c.dropout_ms = log.total_dropout_ms();
    c.strings = log.strings.size();
    c.sync_messages = log.sync_messages;
    for (const auto& [type, n] : log.unknown_messages) c.unknown_messages += n;
    c.parameters = log.parameters.size();
    c.default_parameters = log.default_parameters.size();
    c.truncations = log.truncations;
  }

  Import run() {
    imu();
    magnetometer();
    distance();
    attitude();
    local_position();
    finish();
    return std::move(out_);
  }

 private:
  StreamCount& stream(const std::string& role, const Subscription& s, const std::string& source) {
    used_.insert(&s);
    streams_.push_back(StreamCount{role, instance_name(s), source});
    streams_.back().messages = s.size();
    return streams_.back();
  }

  // A triad of `s` into the sensor rows' `member`, scaled to the column's unit.
  std::optional<double> triad(const Subscription& s, const TimeOf& time, const std::array<Component, 3>& c, double scale,
                              double limit, StreamCount& count, std::optional<Eigen::Vector3d> records::SensorSample::*member) {
    Gate gate(count);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto d = log_.data(s, i);
      const std::optional<std::uint64_t> t = time.at(d, s.time_us[i]);
      const Eigen::Vector3d v = triad_value(d, c, scale);
      if (gate.pass(t, v, limit)) sensors_[*t].*member = v;
    }
    return gate.rate_hz();
  }

  void imu() {
    const Subscription* s = log_.find("sensor_combined", 0);
    if (s == nullptr || s->size() == 0) {
      throw io::InputError(log_.file, 0, "sensor_combined",
                           std::string(s == nullptr ? "no sensor_combined topic" : "sensor_combined has no data") +
                               ": the import needs PX4's IMU samples (topics with data: " + topics_with_data() + ")");
    }
    const Field& gyro = need_field(log_, *s, "gyro_rad", 3);
    const Field& acc = need_field(log_, *s, "accelerometer_m_s2", 3);
    using Limits = records::SensorValueLimits;
    StreamCount& g = stream("gyro", *s, "gyro: sensor_combined.gyro_rad [rad/s] at its timestamp");
    out_.meta.gyro.rate_hz = triad(*s, TimeOf(*s), array_components(gyro), 1.0, Limits::kGyro_rad_s, g,
                                   &records::SensorSample::gyro_rad_s);
    const Field* rel = relative_time(*s, "accelerometer_timestamp_relative");
    StreamCount& a = stream("accelerometer", *s,
                            std::string("accelerometer: sensor_combined.accelerometer_m_s2 [m/s^2] at timestamp") +
                                (rel ? " + accelerometer_timestamp_relative" : ""));
    out_.meta.accelerometer.rate_hz = triad(*s, TimeOf(*s, rel), array_components(acc), 1.0, Limits::kAcc_m_s2, a,
                                            &records::SensorSample::acc_m_s2);
    if (g.written == 0) {
      throw io::InputError(log_.file, 0, "sensor_combined",
                           "no usable gyro sample in " + std::to_string(s->size()) +
                               " sensor_combined messages (time, NaN or beyond the limit)");
    }
  }

  // The magnetometer topic instance the options ask for, or nullptr when auto finds none.
  const Subscription* mag_subscription(const char* topic, bool asked) {
    const Subscription* s = log_.find(topic, options_.mag_instance);
    if (s != nullptr && s->size() > 0) return s;
    if (!asked && options_.mag_instance == 0) return nullptr;
    std::string have;
    for (const Subscription* i : log_.instances(topic)) {
      have += (have.empty() ? "" : ", ") + std::to_string(i->multi_id) + " (" + std::to_string(i->size()) + " messages)";
    }
    throw io::InputError(log_.file, 0, "--mag-instance",
                         std::string(topic) + " instance " + std::to_string(options_.mag_instance) +
                             (s == nullptr ? " is not in the log" : " has no data") + " (its instances: " +
                             (have.empty() ? "none" : have) + ")");
  }

  void magnetometer() {
    using Limits = records::SensorValueLimits;
    const MagTopic want = options_.mag_topic;
    const Subscription* combined = log_.find("sensor_combined", 0);
    const Field* combined_mag = combined ? combined->layout.find("magnetometer_ga") : nullptr;
    if (want == MagTopic::kSensorCombined || (want == MagTopic::kAuto && combined_mag != nullptr)) {
      const Field& f = need_field(log_, *combined, "magnetometer_ga", 3);
      const Field* rel = relative_time(*combined, "magnetometer_timestamp_relative");
      StreamCount& c = stream("magnetometer", *combined,
                              std::string("magnetometer: sensor_combined.magnetometer_ga [gauss] x 100 -> uT at timestamp") +
                                  (rel ? " + magnetometer_timestamp_relative (a reading repeated until the next one)" : ""));
      set_mag(triad(*combined, TimeOf(*combined, rel), array_components(f), kMicroteslaPerGauss, Limits::kMag, c,
                    &records::SensorSample::mag));
      return;
    }
    if (want == MagTopic::kVehicleMagnetometer || want == MagTopic::kAuto) {
      if (const Subscription* s = mag_subscription("vehicle_magnetometer", want != MagTopic::kAuto)) {
        const Field& f = need_field(log_, *s, "magnetometer_ga", 3);
        // A quadnav export --ulog of a log in another unit: its values as they were; else gauss.
        const std::string exported = exported_mag_unit();
        const std::string unit = exported.empty() ? "uT" : exported;
        const double scale = exported.empty() ? kMicroteslaPerGauss : 1.0;
        const std::string what = exported.empty() ? ".magnetometer_ga [gauss] x 100 -> uT (calibrated, body frame)"
                                                  : ".magnetometer_ga in the unit '" + exported + "' of info " +
                                                        px4::kMagUnitInfo + " (a quadnav export)";
        StreamCount& c = stream("magnetometer", *s, "magnetometer: " + instance_name(*s) + what + at_time(*s));
        set_mag(triad(*s, TimeOf(*s), array_components(f), scale, Limits::kMag, c, &records::SensorSample::mag), unit);
        return;
      }
    }
    if (const Subscription* s = mag_subscription("sensor_mag", want != MagTopic::kAuto)) {
      const std::array<Component, 3> xyz{{{&need_field(log_, *s, "x"), 0}, {&need_field(log_, *s, "y"), 0},
                                          {&need_field(log_, *s, "z"), 0}}};
      StreamCount& c = stream("magnetometer", *s,
                              "magnetometer: " + instance_name(*s) +
                                  ".x,y,z [gauss] x 100 -> uT (the driver's reading: PX4's calibration not applied)" +
                                  at_time(*s));
      set_mag(triad(*s, TimeOf(*s), xyz, kMicroteslaPerGauss, Limits::kMag, c, &records::SensorSample::mag));
      return;
    }
    out_.notes.push_back("no magnetometer (sensor_combined.magnetometer_ga, vehicle_magnetometer, sensor_mag): no mag_* columns");
  }

  // The unit of vehicle_magnetometer that `quadnav export --ulog` names in its info when it is
  // not gauss (a normalised or raw log's values are written as they are; px4_export.cpp), if it
  // is a column suffix quadnav takes; else "" (gauss, as PX4 logs it).
  std::string exported_mag_unit() const {
    const auto it = log_.info.find(px4::kMagUnitInfo);
    if (it == log_.info.end() || !it->second.text()) return {};
    const std::string unit = *it->second.text();
    return unit.size() <= 16 && is_identifier(unit) && unit != "uT" ? unit : std::string();
  }

  void set_mag(std::optional<double> rate_hz, const std::string& unit = "uT") {
    if (streams_.back().written == 0) return;
    records::MagnetometerMetadata m;
    m.unit = unit;
    m.normalised = unit == "norm";
    m.rate_hz = rate_hz;
    out_.meta.magnetometer = m;
    out_.sensor_columns.mag_unit = unit;
  }

  // The distance_sensor instance to use: the asked one, else the first with a downward reading.
  const Subscription* distance_subscription() {
    const std::vector<const Subscription*> all = log_.instances("distance_sensor");
    if (options_.distance_instance) {
      for (const Subscription* s : all) {
        if (s->multi_id == *options_.distance_instance) return s;
      }
      throw io::InputError(log_.file, 0, "--distance-instance",
                           "distance_sensor instance " + std::to_string(*options_.distance_instance) +
                               " is not in the log (" + std::to_string(all.size()) + " instances)");
    }
    for (const Subscription* s : all) {
      const Field* o = s->layout.find("orientation");
      if (o == nullptr) continue;
      for (std::size_t i = 0; i < s->size(); ++i) {
        if (read_number(log_.data(*s, i), *o) == kRotationDownwardFacing) return s;
      }
    }
    return nullptr;
  }

  void distance() {
    const Subscription* s = distance_subscription();
    if (s == nullptr) {
      out_.notes.push_back("no downward distance_sensor (orientation 25) with data: no IR Z1");
      return;
    }
    const Field& range = need_field(log_, *s, "current_distance");
    const Field& min_f = need_field(log_, *s, "min_distance");
    const Field& max_f = need_field(log_, *s, "max_distance");
    const Field& orientation = need_field(log_, *s, "orientation");
    const Field* quality = s->layout.find("signal_quality");
    const Field* type = s->layout.find("type");
    StreamCount& c = stream("ir_z1", *s,
                            "IR Z1: " + instance_name(*s) +
                                ".current_distance [m] of the downward (orientation 25) readings inside "
                                "[min_distance, max_distance], at its timestamp");
    Gate gate(c);
    const TimeOf time(*s);
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
    double sensor_type = -1.0;
    for (std::size_t i = 0; i < s->size(); ++i) {
      const auto d = log_.data(*s, i);
      const Eigen::Matrix<double, 1, 1> r(read_number(d, range));
      const double min_m = read_number(d, min_f), max_m = read_number(d, max_f);
      if (read_number(d, orientation) != kRotationDownwardFacing || (quality && read_number(d, *quality) == 0.0)) {
        gate.invalid();
        continue;
      }
      const bool inside = r(0) >= min_m && r(0) <= max_m;
      if (std::isfinite(r(0)) && !inside) {
        ++c.beyond_limit;
        continue;
      }
      const std::optional<std::uint64_t> t = time.at(d, s->time_us[i]);
      if (!gate.pass(t, r, records::SensorValueLimits::kIr_m)) continue;
      sensors_[*t].ir_m[kZ1] = r(0);
      lo = std::min(lo, min_m);
      hi = std::max(hi, std::min(max_m, records::SensorValueLimits::kIr_m));
      if (type) sensor_type = read_number(d, *type);
    }
    if (c.written == 0) return;
    if (!(lo >= 0.0 && lo < hi)) {
      out_.notes.push_back("distance_sensor: range [" + io::format_double(lo) + ", " + io::format_double(hi) +
                           "] m is not a range; Z1's metadata says [0, " + io::format_double(std::max(hi, 1.0)) + "]");
      lo = 0.0;
      hi = std::max(hi, 1.0);
    }
    records::IrSensorMetadata m;
    m.type = sensor_type >= 0.0 && sensor_type < 4.0
                 ? std::string("PX4 distance_sensor (") + px4::kDistanceSensorTypes[static_cast<int>(sensor_type)] + ")"
                 : std::string("PX4 distance_sensor");
    m.min_range_m = lo;
    m.max_range_m = hi;
    m.rate_hz = gate.rate_hz().value_or(1.0);
    m.offset_body_m = Eigen::Vector3d::Zero();  // not in the log
    out_.meta.ir[kZ1] = m;
    out_.sensor_columns.ir[kZ1] = true;
  }

  void attitude() {
    const Subscription* s = log_.find("vehicle_attitude", 0);
    if (s == nullptr || s->size() == 0) {
      out_.notes.push_back("no vehicle_attitude data: no attitude in reference.csv");
      return;
    }
    const Field& q = need_field(log_, *s, "q", 4);
    StreamCount& c = stream("attitude", *s,
                            "attitude: vehicle_attitude.q (w, x, y, z; FRD body to NED, as q_ned_body)" + at_time(*s) +
                                ", PX4's estimate by " + estimator());
    declination_note();
    Gate gate(c);
    const TimeOf time(*s);
    for (std::size_t i = 0; i < s->size(); ++i) {
      const auto d = log_.data(*s, i);
      const Eigen::Vector4d v(read_number(d, q, 0), read_number(d, q, 1), read_number(d, q, 2), read_number(d, q, 3));
      if (v.allFinite() && std::abs(v.norm() - 1.0) > kUnitQuaternionTolerance) {
        gate.invalid();
        continue;
      }
      const std::optional<std::uint64_t> t = time.at(d, s->time_us[i]);
      if (!gate.pass(t, v, records::kMaxReferenceValue)) continue;
      const Eigen::Quaterniond qn = Eigen::Quaterniond(v(0), v(1), v(2), v(3)).normalized();
      records::ReferenceRow& row = reference_[*t];
      row.q_ned_body = qn;
      row.euler_rad = math::euler_from_quat(qn);
    }
  }

  void local_position() {
    const Subscription* s = log_.find("vehicle_local_position", 0);
    if (s == nullptr || s->size() == 0) {
      out_.notes.push_back("no vehicle_local_position data: no position or velocity in reference.csv");
      return;
    }
    const std::array<const Field*, 3> p{&need_field(log_, *s, "x"), &need_field(log_, *s, "y"), &need_field(log_, *s, "z")};
    const std::array<const Field*, 3> v{&need_field(log_, *s, "vx"), &need_field(log_, *s, "vy"),
                                        &need_field(log_, *s, "vz")};
    struct Group {
      const char* role;
      std::array<const Field*, 3> fields;
      std::array<const Field*, 2> valid;
      std::optional<Eigen::Vector3d> records::ReferenceRow::*member;
      std::string source;
    };
    const Group groups[] = {
        {"position", p, {s->layout.find("xy_valid"), s->layout.find("z_valid")}, &records::ReferenceRow::position_ned_m,
         "position: vehicle_local_position.x,y,z [m, NED from PX4's local origin] where xy_valid and z_valid," +
             at_time(*s)},
        {"velocity", v, {s->layout.find("v_xy_valid"), s->layout.find("v_z_valid")},
         &records::ReferenceRow::velocity_ned_m_s,
         "velocity: vehicle_local_position.vx,vy,vz [m/s, NED] where v_xy_valid and v_z_valid," + at_time(*s)}};
    const TimeOf time(*s);
    for (const Group& g : groups) {
      StreamCount& c = stream(g.role, *s, g.source);
      Gate gate(c);
      for (std::size_t i = 0; i < s->size(); ++i) {
        const auto d = log_.data(*s, i);
        if ((g.valid[0] && read_number(d, *g.valid[0]) == 0.0) || (g.valid[1] && read_number(d, *g.valid[1]) == 0.0)) {
          gate.invalid();
          continue;
        }
        const std::array<Component, 3> comp{{{g.fields[0], 0}, {g.fields[1], 0}, {g.fields[2], 0}}};
        const Eigen::Vector3d x = triad_value(d, comp, 1.0);
        const std::optional<std::uint64_t> t = time.at(d, s->time_us[i]);
        if (gate.pass(t, x, records::kMaxReferenceValue)) reference_[*t].*g.member = x;
      }
    }
  }

  double parameter(const char* name, double otherwise) const {
    const auto it = log_.parameters.find(name);
    return it == log_.parameters.end() ? otherwise : it->second.value;
  }

  // Which of PX4's estimators wrote vehicle_attitude: SYS_MC_EST_GROUP 2 is EKF2, 1 the
  // complementary attitude_estimator_q with the LPE position estimator (PX4 1.6 ... 1.13).
  std::string estimator() const {
    const double group = parameter("SYS_MC_EST_GROUP", -1.0);
    if (group == 2.0) return "EKF2 (SYS_MC_EST_GROUP 2)";
    if (group == 1.0) return "attitude_estimator_q (SYS_MC_EST_GROUP 1: Q and LPE, not EKF2)";
    if (group < 0.0) return "the estimator of the log (no SYS_MC_EST_GROUP)";
    return "the estimator of SYS_MC_EST_GROUP " + io::format_double(group);
  }

  // PX4 refers its heading to true north through a declination parameter [deg]; an estimate that
  // takes north from the magnetometer (magnetic north) differs from it by that much in heading.
  void declination_note() {
    const char* name = parameter("SYS_MC_EST_GROUP", 2.0) == 1.0 ? "ATT_MAG_DECL" : "EKF2_MAG_DECL";
    const double decl_deg = parameter(name, 0.0);
    if (decl_deg == 0.0) return;
    out_.notes.push_back("PX4's heading is referred to true north with " + std::string(name) + " = " +
                         io::format_double(std::round(decl_deg * 1e4) / 1e4) +  // a float parameter
                         " deg (magnetic declination): an estimate referred to magnetic north differs by it in heading");
  }

  std::string topics_with_data() const {
    std::string s;
    for (const Subscription& sub : log_.subscriptions) {
      if (sub.size() > 0) s += (s.empty() ? "" : ", ") + instance_name(sub);
    }
    return s.empty() ? "none" : s;
  }

  void finish() {
    // t = 0: the earliest sample imported, so that every time is >= 0.
    std::uint64_t t0 = sensors_.begin()->first;
    if (!reference_.empty()) t0 = std::min(t0, reference_.begin()->first);
    out_.time_origin_us = t0;
    out_.sensors.reserve(sensors_.size());
    for (auto& [t, row] : sensors_) {
      row.time_us = t - t0;
      out_.sensors.push_back(std::move(row));
    }
    for (auto& [t, row] : reference_) {
      row.time_us = t - t0;
      out_.reference.push_back(std::move(row));
    }
    records::SensorColumns& sc = out_.sensor_columns;
    sc.gyro = true;
    sc.acc = out_.meta.accelerometer.rate_hz.has_value() || std::any_of(out_.sensors.begin(), out_.sensors.end(),
                                                                         [](const auto& r) { return r.acc_m_s2.has_value(); });
    records::ReferenceColumns& rc = out_.reference_columns;
    rc = records::ReferenceColumns{false, false, false, false, false, false, false, false, false, false};
    for (const records::ReferenceRow& r : out_.reference) {
      rc.position = rc.position || r.position_ned_m.has_value();
      rc.velocity_ned = rc.velocity_ned || r.velocity_ned_m_s.has_value();
      rc.euler = rc.quaternion = rc.quaternion || r.q_ned_body.has_value();
    }
    for (const Subscription& sub : log_.subscriptions) {
      if (sub.size() > 0 && !used_.contains(&sub)) out_.unused_topics.push_back(instance_name(sub));
    }
    out_.streams.assign(streams_.begin(), streams_.end());
    metadata();
  }

  void metadata() {
    records::LogMetadata& m = out_.meta;
    m.source.tool = "quadnav import ulog";
    m.source.version = records::quadnav_version();
    std::string d = "PX4 ULog (version " + std::to_string(log_.version) + ")";
    for (const StreamCount& c : out_.streams) {
      if (c.written > 0) d += "; " + c.source;
    }
    d += "; t_s = (PX4 time [us] - source.time_origin_us) / 1e6";
    m.source.description = d;
    m.source.inputs = {log_.file};
    m.source.time_origin_us = out_.time_origin_us;
    const auto info_text = [&](const char* key) {
      const auto it = log_.info.find(key);
      return it != log_.info.end() && it->second.text() ? printable(*it->second.text(), 200) : std::string();
    };
    m.source.system = info_text("sys_name");
    m.source.hardware = info_text("ver_hw");
    m.source.software = info_text("ver_sw");
  }

  const Log& log_;
  ImportOptions options_;
  Import out_;
  std::deque<StreamCount> streams_;  // a deque: the counters handed out stay where they are
  SensorRows sensors_;
  ReferenceRows reference_;
  std::set<const Subscription*> used_;
};

std::string json_strings(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + io::json_escape(v[i]);
  return s + "]";
}

}  // namespace

const char* mag_topic_name(MagTopic topic) {
  switch (topic) {
    case MagTopic::kAuto: return "auto";
    case MagTopic::kSensorCombined: return "sensor_combined";
    case MagTopic::kVehicleMagnetometer: return "vehicle_magnetometer";
    case MagTopic::kSensorMag: return "sensor_mag";
  }
  return "?";
}

Import import_px4(const Log& log, const ImportOptions& options) { return Importer(log, options).run(); }

void write_import(const Import& imported, const std::string& dir) {
  const std::filesystem::path out(dir);
  records::SensorCsvWriter sensors((out / "sensors.csv").string(), imported.sensor_columns);
  for (const records::SensorSample& r : imported.sensors) sensors.write(r);
  std::optional<records::ReferenceCsvWriter> reference;
  if (!imported.reference.empty()) {
    reference.emplace((out / "reference.csv").string(), imported.reference_columns);
    for (const records::ReferenceRow& r : imported.reference) reference->write(r);
  }
  io::JsonObject j;
  j.add("imported", imported.file);
  j.add("time_origin_us", static_cast<unsigned long long>(imported.time_origin_us));
  j.add("sensor_rows", imported.sensors.size()).add("reference_rows", imported.reference.size());
  const LogCounts& lc = imported.log;
  io::JsonObject ulog;
  ulog.add("version", static_cast<int>(lc.version)).add("appended_data", lc.appended_data);
  ulog.add("messages", lc.messages).add("data_messages", lc.data_messages);
  ulog.add("topics", lc.topics).add("topics_with_data", lc.topics_with_data);
  ulog.add("dropouts", lc.dropouts).add("dropout_ms", lc.dropout_ms);
  ulog.add("logged_strings", lc.strings).add("sync_messages", lc.sync_messages);
  ulog.add("unknown_messages", lc.unknown_messages);
  ulog.add("parameters", lc.parameters).add("default_parameters", lc.default_parameters);
  std::string cut = "[";
  for (std::size_t i = 0; i < lc.truncations.size(); ++i) {
    const Truncation& t = lc.truncations[i];
    io::JsonObject o;
    o.add("offset", t.offset).add("bytes", t.bytes);
    if (t.resumed_at) o.add("resumed_at", *t.resumed_at);
    cut += (i ? ", " : "") + o.str();
  }
  ulog.add_raw("truncations", cut + "]");
  j.add("ulog", ulog);
  io::JsonObject streams;
  for (const StreamCount& c : imported.streams) {
    io::JsonObject s;
    s.add("topic", c.topic).add("source", c.source).add("messages", c.messages).add("written", c.written);
    s.add("repeated", c.repeated).add("time_not_increasing", c.time_not_increasing).add("non_finite", c.non_finite);
    s.add("beyond_limit", c.beyond_limit).add("invalid", c.invalid);
    streams.add(c.role, s);
  }
  j.add("streams", streams);
  j.add_raw("unused_topics", json_strings(imported.unused_topics));
  j.add_raw("notes", json_strings(imported.notes));
  sensors.commit();
  if (reference) reference->commit();
  records::write_metadata((out / "meta.yaml").string(), imported.meta);
  io::write_text_file((out / "import.json").string(), j.str(2) + "\n");
}

}  // namespace quadnav::ulog
