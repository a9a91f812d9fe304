#include "quadnav/replay/setup.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "quadnav/estimation/log_setup.hpp"
#include "quadnav/io/error.hpp"

namespace quadnav::replay {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Two values of one setup quantity agree to this relative tolerance (a metadata file and a config
// written from the same numbers agree to the last digits; a real difference is far larger).
constexpr double kTolerance = 1e-9;
bool differ(double a, double b) { return std::abs(a - b) > kTolerance * std::max(1.0, std::abs(b)); }
std::string num(double v) { return io::format_double(v); }

std::string ir_list(estimation::IrMask mask) { return mask ? estimation::ir_mask_name(mask) : std::string("none"); }

struct Resolver {
  EstimateConfig& config;
  const records::LogMetadata& meta;
  bool allow_override;
  SetupReport& report;

  // True when the config's value of `key` is to be used over the metadata's: the config gave the
  // key and it differs, and overriding is allowed; a difference without it is an InputError.
  bool config_wins(const std::string& key, bool differs, const std::string& config_value,
                   const std::string& meta_key, const std::string& meta_value) {
    const auto it = config.setup_keys.find(key);
    if (it == config.setup_keys.end() || !differs) return false;
    const std::string here = it->second.file + ":" + std::to_string(it->second.line) + " (" + key + ")";
    if (!allow_override) {
      throw io::InputError(it->second.file, it->second.line, key,
                           "gives " + config_value + ", but the log's metadata " + meta.where(meta_key) + " says " +
                               meta_value +
                               "; remove the key to use the log's setup, or pass --override-metadata to use this value "
                               "(the run then reports it)");
    }
    report.overrides.push_back(here + " = " + config_value + " used over " + meta.where(meta_key) + " = " + meta_value);
    return true;
  }

  void room() {
    if (!meta.room) {
      report.notes.push_back("the log's metadata has no room: the room of the config or the defaults (App. A-2)");
      return;
    }
    math::Room& r = config.full_setup.room;
    const math::Room& m = *meta.room;
    const auto size = [&](const char* k, double& mine, double theirs) {
      const std::string key = std::string("room.") + k;
      if (!config_wins(key, differ(mine, theirs), num(mine), key, num(theirs))) mine = theirs;
    };
    size("x_room_m", r.x_room_m, m.x_room_m);
    size("y_room_m", r.y_room_m, m.y_room_m);
    size("z_room_m", r.z_room_m, m.z_room_m);
    const std::string meta_psi = meta.lines.count("room.psi_room_deg") ? "room.psi_room_deg" : "room.psi_room_rad";
    if (!config_wins("room.psi_room_deg", differ(r.psi_room_rad, m.psi_room_rad), num(r.psi_room_rad / kDeg) + " deg",
                     meta_psi, num(m.psi_room_rad / kDeg) + " deg")) {
      r.psi_room_rad = m.psi_room_rad;
    }
    config.ahrs_setup.room = r;
  }

  void field() {
    if (config.estimate_mag_reference) {
      report.notes.push_back(
          "magnetometer.estimate_reference: the reference field is measured over the init window, not taken from "
          "the log's metadata");
    }
    if (!meta.magnetometer || (!meta.magnetometer->reference_ned && !meta.magnetometer->inclination_rad)) {
      report.notes.push_back("the log's metadata has no reference field: the config's or the defaults (App. A-2)");
      return;
    }
    estimation::FullSetup theirs = config.full_setup;  // the resolved room, the metadata's field
    estimation::FullSetup from_meta;
    estimation::apply_metadata(meta, from_meta);
    theirs.mag_reference_ned = from_meta.mag_reference_ned;
    theirs.mag_inclination_rad = from_meta.mag_inclination_rad;
    theirs.mag_declination_rad = from_meta.mag_declination_rad;
    const Eigen::Vector3d a = config.full_setup.reference_ned(), b = theirs.reference_ned();
    std::string key;
    for (const char* k : {"magnetometer.reference_ned", "magnetometer.inclination_deg", "magnetometer.declination_deg"}) {
      if (key.empty() && config.setup_keys.count(k)) key = k;
    }
    const auto vec = [](const Eigen::Vector3d& v) {
      std::string out = "[";
      for (int i = 0; i < 3; ++i) out.append(i ? ", " : "").append(num(v(i)));
      return out.append("]");
    };
    const std::string meta_key = meta.magnetometer->reference_ned ? "magnetometer.reference_ned" : "magnetometer.inclination_rad";
    if (!key.empty() && config_wins(key, (a - b).norm() > kTolerance, "the unit field " + vec(a), meta_key,
                                    "the unit field " + vec(b))) {
      return;
    }
    for (estimation::AhrsSetup* s : {&config.ahrs_setup}) {
      s->mag_reference_ned = theirs.mag_reference_ned;
      s->mag_inclination_rad = theirs.mag_inclination_rad;
      s->mag_declination_rad = theirs.mag_declination_rad;
    }
    config.full_setup.mag_reference_ned = theirs.mag_reference_ned;
    config.full_setup.mag_inclination_rad = theirs.mag_inclination_rad;
    config.full_setup.mag_declination_rad = theirs.mag_declination_rad;
  }

  void imu_limits() {
    estimation::ImuGuardConfig& g = config.full_tuning.imu_guard;
    if (meta.gyro.full_scale &&
        !config_wins("full.imu_guard.gyro_limit_deg_s", differ(g.gyro_limit_rad_s, *meta.gyro.full_scale),
                     num(g.gyro_limit_rad_s / kDeg) + " deg/s", "gyro.full_scale",
                     num(*meta.gyro.full_scale / kDeg) + " deg/s")) {
      g.gyro_limit_rad_s = *meta.gyro.full_scale;
    }
    if (meta.accelerometer.full_scale &&
        !config_wins("full.imu_guard.acc_limit_m_s2", differ(g.acc_limit_m_s2, *meta.accelerometer.full_scale),
                     num(g.acc_limit_m_s2) + " m/s^2", "accelerometer.full_scale",
                     num(*meta.accelerometer.full_scale) + " m/s^2")) {
      g.acc_limit_m_s2 = *meta.accelerometer.full_scale;
    }
  }
};

// A log whose columns say otherwise than its metadata cannot be trusted to either.
void check_columns(const records::LogMetadata& meta, const records::SensorLog& log) {
  const std::string& unit = log.columns.mag_unit;
  if (meta.magnetometer && unit.empty()) {
    throw io::InputError(log.file, 1, "mag_x_" + meta.magnetometer->unit,
                         "the log's metadata " + meta.where("magnetometer.unit") + " lists a magnetometer, but " +
                             "the file has no mag_* columns");
  }
  if (!meta.magnetometer && !unit.empty()) {
    throw io::InputError(log.file, 1, "mag_x_" + unit,
                         "the file has magnetometer columns, but its metadata " + meta.file + " lists no magnetometer");
  }
  if (meta.magnetometer && unit != meta.magnetometer->unit) {
    throw io::InputError(log.file, 1, "mag_x_" + unit,
                         "the magnetometer columns are in '" + unit + "', but the log's metadata " +
                             meta.where("magnetometer.unit") + " says '" + meta.magnetometer->unit + "'");
  }
  for (std::size_t i = 0; i < records::kIrCount; ++i) {
    const std::string name(math::ir_sensor_name(static_cast<math::IrSensor>(i)));
    if (log.columns.ir[i] && !meta.ir[i]) {
      throw io::InputError(log.file, 1, records::ir_column(i),
                           "the file has the column of IR sensor " + name + ", but its metadata " + meta.file +
                               " lists no " + name + " (sensors: " + ir_list(meta.ir_mask()) + ")");
    }
    if (!log.columns.ir[i] && meta.ir[i]) {
      throw io::InputError(log.file, 1, records::ir_column(i),
                           "the log's metadata " + meta.where("ir." + name + ".type") + " lists IR sensor " + name +
                               ", but the file has no " + records::ir_column(i) + " column");
    }
  }
}

}  // namespace

IrRequest ir_request(const std::string& text, const std::string& key) {
  IrRequest request;
  if (!text.empty()) {
    try {
      request.mask = estimation::parse_ir_mask(text);
    } catch (const std::invalid_argument& e) {
      throw io::InputError("", 0, key, e.what());
    }
    request.given = true;
  }
  return request;
}

EstimateConfig base_estimate_config(FilterKind filter, const std::string& profile, const std::string& config_path) {
  EstimateConfig cfg;
  if (!profile.empty()) cfg = estimate_config_for(estimation::parse_profile(profile));
  cfg.filter = filter;
  if (!config_path.empty()) cfg = load_estimate_config(config_path, cfg);
  return cfg;
}

estimation::IrMask requested_ir(const IrRequest& ir, estimation::IrMask present, const std::string& what) {
  if (!ir.given) return present;
  const estimation::IrMask missing = ir.mask & static_cast<estimation::IrMask>(~present);
  if (missing != 0) {
    throw io::InputError("", 0, "--ir",
                         "asks for " + ir_list(missing) + ", which " + what + " does not have (its IR sensors: " +
                             ir_list(present) + ")");
  }
  return ir.mask;
}

SetupReport resolve_setup(EstimateConfig& config, const records::LogMetadata* meta, const records::SensorLog* log,
                          const IrRequest& ir, bool allow_override) {
  SetupReport report;
  if (meta == nullptr) {
    const std::string looked = log ? " (looked for " + records::metadata_path_for(log->file) + ")" : std::string();
    report.notes.push_back("no log metadata" + looked +
                           ": the room, the reference field, gravity and the IR mounting are the config's or the "
                           "thesis defaults (App. A-2), not known to match the log");
    estimation::IrMask present = estimation::kAllIr;
    if (log) {
      present = 0;
      for (std::size_t i = 0; i < records::kIrCount; ++i) {
        if (log->columns.ir[i]) present = static_cast<estimation::IrMask>(present | (1u << i));
      }
    }
    config.ir = ir.given ? ir.mask : present;
    return report;
  }
  report.metadata_file = meta->file;
  if (log) check_columns(*meta, *log);
  Resolver r{config, *meta, allow_override, report};
  r.room();
  r.field();
  r.imu_limits();
  if (meta->gravity_m_s2) config.full_setup.gravity_m_s2 = config.ahrs_setup.gravity_m_s2 = *meta->gravity_m_s2;
  for (std::size_t i = 0; i < records::kIrCount; ++i) {
    if (meta->ir[i]) config.full_setup.ir_offsets_body_m[i] = meta->ir[i]->offset_body_m;
  }
  config.ir = requested_ir(ir, meta->ir_mask(), "the log (" + meta->file + ")");
  return report;
}

io::JsonObject SetupReport::json(const EstimateConfig& config) const {
  io::JsonObject j;
  if (metadata_file.empty()) {
    j.add_raw("metadata", "null");
  } else {
    j.add("metadata", metadata_file);
  }
  const math::Room& room = config.full_setup.room;
  j.add("room_m", std::vector<double>{room.x_room_m, room.y_room_m, room.z_room_m});
  j.add("psi_room_deg", room.psi_room_rad / kDeg);
  const Eigen::Vector3d m = config.full_setup.reference_ned();
  j.add("mag_reference_ned", std::vector<double>{m(0), m(1), m(2)});
  j.add("gravity_m_s2", config.full_setup.gravity_m_s2);
  j.add("ir", ir_list(config.ir));
  const auto list = [](const std::vector<std::string>& items) {
    std::string out = "[";
    for (std::size_t i = 0; i < items.size(); ++i) out.append(i ? ", " : "").append(io::json_escape(items[i]));
    return out.append("]");
  };
  j.add_raw("overrides", list(overrides));
  j.add_raw("notes", list(notes));
  return j;
}

}  // namespace quadnav::replay
