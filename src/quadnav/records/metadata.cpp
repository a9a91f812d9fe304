#include "quadnav/records/metadata.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"
#include "quadnav/io/output.hpp"

namespace quadnav::records {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using io::ConfigNode;
using io::Range;

// A double-quoted YAML scalar (io::json_escape quotes and escapes; JSON strings are YAML).
std::string quoted(const std::string& s) { return io::json_escape(s); }
std::string num(double v) { return io::format_double(v); }
std::string vec3(const Eigen::Vector3d& v) {
  std::string out(1, '[');
  for (int i = 0; i < 3; ++i) {
    if (i > 0) out += ", ";
    out += num(v(i));
  }
  out += ']';
  return out;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void remember(LogMetadata& m, const ConfigNode& node, const std::string& key) {
  if (node.has(key)) m.lines[node.path().empty() ? key : node.path() + "." + key] = node.child_line(key);
}

// An angle given as `<stem>_rad` (as quadnav writes it: exact) or `<stem>_deg` (by hand), not both.
std::optional<double> read_angle(const ConfigNode& n, const std::string& stem, double max_deg, LogMetadata& m) {
  const std::string rad = stem + "_rad", deg = stem + "_deg";
  if (n.has(rad) && n.has(deg)) n.fail(deg, "give " + rad + " or " + deg + ", not both");
  double v = 0.0;
  if (n.has(rad)) {
    n.read_double(rad, v, Range::between(-max_deg * kDeg, max_deg * kDeg));
    remember(m, n, rad);
    return v;
  }
  if (n.has(deg)) {
    n.read_double(deg, v, Range::between(-max_deg, max_deg));
    remember(m, n, deg);
    return v * kDeg;
  }
  n.mark_used(rad);
  n.mark_used(deg);
  return std::nullopt;
}

// "<value>   # = <deg> deg": radians written exactly, degrees for the reader.
std::string angle(double rad) { return num(rad) + "   # = " + num(std::round(rad / kDeg * 1e9) / 1e9) + " deg"; }

void read_triad(const ConfigNode& n, TriadMetadata& t, LogMetadata& m) {
  double v = 0.0;
  if (n.has("rate_hz")) {
    n.read_double("rate_hz", v, Range::rate_hz());
    t.rate_hz = v;
    remember(m, n, "rate_hz");
  }
  if (n.has("full_scale")) {
    n.read_double("full_scale", v, Range::positive());
    t.full_scale = v;
    remember(m, n, "full_scale");
  }
}

}  // namespace

std::string quadnav_version() { return QUADNAV_VERSION; }

std::string LogMetadata::where(const std::string& key) const {
  const auto it = lines.find(key);
  if (file.empty() || it == lines.end()) return "the log's metadata (" + key + ")";
  return file + ":" + std::to_string(it->second) + " (" + key + ")";
}

std::uint8_t LogMetadata::ir_mask() const {
  std::uint8_t mask = 0;
  for (std::size_t i = 0; i < kIrCount; ++i) {
    if (ir[i]) mask = static_cast<std::uint8_t>(mask | (1u << i));
  }
  return mask;
}

std::string metadata_path_for(const std::string& log_file) {
  const std::filesystem::path p(log_file);
  const std::string name = p.filename().string();
  for (const char* role : {"sensors.csv", "truth.csv", "reference.csv", "estimate.csv"}) {
    if (!ends_with(name, role)) continue;
    const std::string prefix = name.substr(0, name.size() - std::string(role).size());
    if (prefix.empty() || prefix.back() == '.' || prefix.back() == '_' || prefix.back() == '-') {
      return (p.parent_path() / (prefix + "meta.yaml")).string();
    }
  }
  const std::string stem = ends_with(name, ".csv") ? name.substr(0, name.size() - 4) : name;
  return (p.parent_path() / (stem + ".meta.yaml")).string();
}

LogMetadata parse_metadata(const std::string& yaml, const std::string& source_name) {
  const ConfigNode root = ConfigNode::load_string(yaml, source_name);
  if (!root.is_map()) throw io::InputError(source_name, root.line(), "", "log metadata must be a YAML map");
  LogMetadata m;
  m.file = source_name;
  std::int64_t format = 0;
  if (!root.has("quadnav_log_format")) {
    throw io::InputError(source_name, 1, "quadnav_log_format",
                         "missing: not a quadnav log metadata file (docs/log-format.md)");
  }
  root.read_int("quadnav_log_format", format, 1);
  if (format > kLogFormatVersion) {
    root.fail("quadnav_log_format", "format " + std::to_string(format) + " is newer than this quadnav reads (" +
                                        std::to_string(kLogFormatVersion) + "); update quadnav");
  }
  m.format = static_cast<int>(format);
  if (const auto s = root.optional_child("source")) {
    s->read_string("tool", m.source.tool);
    s->read_string("version", m.source.version);
    s->read_string("description", m.source.description);
    if (const auto in = s->optional_child("inputs")) {
      if (!in->is_sequence()) in->fail("", "must be a list of file names");
      for (const auto& e : in->elements()) m.source.inputs.push_back(e.as_string());
    }
    if (s->has("seed")) {
      std::uint64_t seed = 0;
      s->read_uint64("seed", seed);
      m.source.seed = seed;
    }
    if (s->has("time_origin_us")) {
      std::uint64_t t0 = 0;
      s->read_uint64("time_origin_us", t0);
      m.source.time_origin_us = t0;
    }
    s->read_string("system", m.source.system);
    s->read_string("hardware", m.source.hardware);
    s->read_string("software", m.source.software);
  }
  if (root.has("gravity_m_s2")) {
    double g = 0.0;
    root.read_double("gravity_m_s2", g, Range::between(0.1, 100.0));
    m.gravity_m_s2 = g;
    remember(m, root, "gravity_m_s2");
  }
  if (const auto r = root.optional_child("room")) {
    math::Room room;
    room.x_room_m = r->require_double("x_room_m", Range::room_m());
    room.y_room_m = r->require_double("y_room_m", Range::room_m());
    room.z_room_m = r->require_double("z_room_m", Range::room_m());
    room.psi_room_rad = read_angle(*r, "psi_room", 360.0, m).value_or(0.0);
    for (const char* k : {"x_room_m", "y_room_m", "z_room_m"}) remember(m, *r, k);
    m.room = room;
  }
  if (const auto g = root.optional_child("magnetometer")) {
    MagnetometerMetadata mag;
    g->read_string("unit", mag.unit);
    if (mag.unit.empty()) g->fail("unit", "must not be empty (the suffix of the mag_* columns)");
    g->read_bool("normalised", mag.normalised);
    double v = 0.0;
    if (g->has("rate_hz")) {
      g->read_double("rate_hz", v, Range::rate_hz());
      mag.rate_hz = v;
    }
    if (g->has("reference_ned")) {
      double ref[3] = {0, 0, 0};
      g->read_vector("reference_ned", ref, 3, Range::between(-1e6, 1e6));
      const Eigen::Vector3d r(ref[0], ref[1], ref[2]);
      if (!(r.norm() > 0.0)) g->fail("reference_ned", "must not be zero");
      if (!(std::hypot(r.x(), r.y()) >= 1e-6 * r.norm())) {
        g->fail("reference_ned", "has no horizontal component: the magnetometer would give no heading");
      }
      // A unit vector as written reads back bit for bit; anything else is normalised.
      mag.reference_ned = std::abs(r.norm() - 1.0) <= 1e-12 ? r : Eigen::Vector3d(r.normalized());
    }
    mag.inclination_rad = read_angle(*g, "inclination", io::limits::kMaxInclination_deg, m);
    mag.declination_rad = read_angle(*g, "declination", 180.0, m);
    if (mag.inclination_rad.has_value() != mag.declination_rad.has_value()) {
      g->fail(mag.inclination_rad ? "declination_rad" : "inclination_rad", "inclination and declination go together");
    }
    for (const char* k : {"unit", "reference_ned", "rate_hz"}) remember(m, *g, k);
    m.magnetometer = mag;
  }
  if (const auto g = root.optional_child("gyro")) read_triad(*g, m.gyro, m);
  if (const auto a = root.optional_child("accelerometer")) read_triad(*a, m.accelerometer, m);
  if (const auto ir = root.optional_child("ir")) {
    if (!ir->is_map() && !ir->is_null()) ir->fail("", "must be a map from sensor name (X1 ... Z2) to its setup");
    for (std::size_t i = 0; i < kIrCount; ++i) {
      const std::string name(math::ir_sensor_name(static_cast<math::IrSensor>(i)));
      const auto s = ir->optional_child(name);
      if (!s) continue;
      IrSensorMetadata d;
      s->read_string("type", d.type);
      d.min_range_m = s->require_double("min_range_m", Range::non_negative());
      d.max_range_m = s->require_double("max_range_m", Range::positive());
      if (!(d.min_range_m < d.max_range_m)) s->fail("max_range_m", "must be greater than min_range_m");
      d.rate_hz = s->require_double("rate_hz", Range::rate_hz());
      double off[3] = {0, 0, 0};
      s->read_vector("offset_body_m", off, 3, Range::between(-10.0, 10.0));
      d.offset_body_m = Eigen::Vector3d(off[0], off[1], off[2]);
      if (s->has("noise_sigma_m")) {
        double sigma = 0.0;
        s->read_double("noise_sigma_m", sigma, Range::sigma());
        d.noise_sigma_m = sigma;
      }
      for (const char* k : {"type", "min_range_m", "max_range_m", "rate_hz", "offset_body_m"}) remember(m, *s, k);
      m.ir[i] = d;
    }
  }
  root.check_unknown_keys();
  return m;
}

LogMetadata read_metadata(const std::string& path) { return parse_metadata(io::read_input_file(path, io::kYamlLimits), path); }

std::optional<LogMetadata> find_metadata(const std::string& log_file) {
  const std::string path = metadata_path_for(log_file);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  return read_metadata(path);
}

std::string format_metadata(const LogMetadata& m) {
  std::ostringstream o;
  o << "# quadnav log metadata (docs/log-format.md): the setup this log was recorded in.\n";
  o << "quadnav_log_format: " << m.format << "\n";
  o << "source:\n";
  o << "  tool: " << quoted(m.source.tool) << "\n";
  o << "  version: " << quoted(m.source.version) << "\n";
  if (!m.source.description.empty()) o << "  description: " << quoted(m.source.description) << "\n";
  if (!m.source.inputs.empty()) {
    o << "  inputs:\n";
    for (const auto& f : m.source.inputs) o << "    - " << quoted(f) << "\n";
  }
  if (m.source.seed) o << "  seed: " << *m.source.seed << "\n";
  if (m.source.time_origin_us) {
    o << "  time_origin_us: " << *m.source.time_origin_us << "   # the source's clock at t_s = 0 [us]\n";
  }
  if (!m.source.system.empty()) o << "  system: " << quoted(m.source.system) << "\n";
  if (!m.source.hardware.empty()) o << "  hardware: " << quoted(m.source.hardware) << "\n";
  if (!m.source.software.empty()) o << "  software: " << quoted(m.source.software) << "\n";
  if (m.gravity_m_s2) o << "gravity_m_s2: " << num(*m.gravity_m_s2) << "\n";
  if (m.room) {
    o << "room:                      # the box (5-9): x in [0, x], y in [0, y], z in [-z, 0]\n";
    o << "  x_room_m: " << num(m.room->x_room_m) << "\n";
    o << "  y_room_m: " << num(m.room->y_room_m) << "\n";
    o << "  z_room_m: " << num(m.room->z_room_m) << "\n";
    o << "  psi_room_rad: " << angle(m.room->psi_room_rad) << "\n";
  }
  if (m.magnetometer) {
    const MagnetometerMetadata& g = *m.magnetometer;
    o << "magnetometer:\n";
    o << "  unit: " << quoted(g.unit) << "          # suffix of the mag_* columns\n";
    o << "  normalised: " << (g.normalised ? "true" : "false") << "\n";
    if (g.rate_hz) o << "  rate_hz: " << num(*g.rate_hz) << "\n";
    if (g.reference_ned) o << "  reference_ned: " << vec3(*g.reference_ned) << "   # unit field, room frame\n";
    if (g.inclination_rad && g.declination_rad) {
      o << "  inclination_rad: " << angle(*g.inclination_rad) << "\n";
      o << "  declination_rad: " << angle(*g.declination_rad) << "\n";
    }
  }
  const auto triad = [&o](const char* name, const TriadMetadata& t, const char* unit) {
    if (!t.rate_hz && !t.full_scale) return;
    o << name << ":\n";
    if (t.rate_hz) o << "  rate_hz: " << num(*t.rate_hz) << "\n";
    if (t.full_scale) o << "  full_scale: " << num(*t.full_scale) << "   # [" << unit << "]\n";
  };
  triad("gyro", m.gyro, "rad/s");
  triad("accelerometer", m.accelerometer, "m/s^2");
  o << "ir:                        # the rangers on the vehicle; one not listed is absent\n";
  bool any = false;
  for (std::size_t i = 0; i < kIrCount; ++i) {
    if (!m.ir[i]) continue;
    any = true;
    const IrSensorMetadata& d = *m.ir[i];
    o << "  " << math::ir_sensor_name(static_cast<math::IrSensor>(i)) << ": {type: " << quoted(d.type)
      << ", min_range_m: " << num(d.min_range_m) << ", max_range_m: " << num(d.max_range_m)
      << ", rate_hz: " << num(d.rate_hz) << ", offset_body_m: " << vec3(d.offset_body_m);
    if (d.noise_sigma_m) o << ", noise_sigma_m: " << num(*d.noise_sigma_m);
    o << "}\n";
  }
  if (!any) o << "  {}\n";
  return o.str();
}

void write_metadata(const std::string& path, const LogMetadata& meta) { io::write_text_file(path, format_metadata(meta)); }

}  // namespace quadnav::records
