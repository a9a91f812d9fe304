#include "quadnav/calibration/calibration_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"

namespace quadnav::calibration {

std::string_view ir_type_name(IrType type) {
  switch (type) {
    case IrType::kGp2y0a02yk: return "gp2y0a02yk";
    case IrType::kGp2y0a700k0f: return "gp2y0a700k0f";
  }
  return "?";
}

std::string_view ir_channel_name(IrChannel channel) {
  switch (channel) {
    case IrChannel::kX1: return "x1";
    case IrChannel::kX2: return "x2";
    case IrChannel::kY1: return "y1";
    case IrChannel::kY2: return "y2";
    case IrChannel::kZ1: return "z1";
    case IrChannel::kZ2: return "z2";
  }
  return "?";
}

std::string_view static_mode_name(StaticMode mode) {
  switch (mode) {
    case StaticMode::kAuto: return "auto";
    case StaticMode::kRange: return "range";
    case StaticMode::kNone: return "none";
  }
  return "?";
}

void validate(const CalibrationConfig& c) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
  };
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    require(std::isfinite(c.gyro.scale_rad_s_per_count[i]) && c.gyro.scale_rad_s_per_count[i] != 0.0,
            "gyro.scale_rad_s_per_count must be finite and non-zero");
    require(std::isfinite(c.accelerometer.scale_m_s2_per_count[i]) &&
                c.accelerometer.scale_m_s2_per_count[i] != 0.0,
            "accelerometer.scale_m_s2_per_count must be finite and non-zero");
  }
  const StaticSegmentConfig& s = c.static_segment;
  if (s.mode == StaticMode::kRange) require(s.t_end_s > s.t_start_s, "static_segment.t_end_s must exceed t_start_s");
  require(s.max_duration_s >= s.min_duration_s, "static_segment.max_duration_s must be >= min_duration_s");
  for (const IrTypeParams& t : c.ir.types) {
    require(t.curve.a_count_m > 0.0 && std::isfinite(t.curve.a_count_m) && std::isfinite(t.curve.b_m),
            "ir.<type>.a_count_m must be finite and > 0, b_m finite");
    require(t.max_window >= 1 && t.median_window >= 1, "ir.<type>.max_window and median_window must be >= 1");
    require(std::isfinite(t.bias_correction_m), "ir.<type>.bias_correction_m must be finite");
    require(t.max_range_m > t.min_range_m, "ir.<type>.max_range_m must exceed min_range_m");
    require(t.min_range_m > t.curve.b_m, "ir.<type>.min_range_m must exceed b_m (the curve's pole)");
  }
  if (c.ir.downward_pair) {
    require(c.ir.channel_type[4] != c.ir.channel_type[5],
            "ir.types.z1 and ir.types.z2 must differ when ir.downward_pair is true (9-1-4)");
  }
}

namespace {

using io::ConfigNode;
using io::Range;

// Reads keys of one map, enforcing presence when every key is required.
class Reader {
 public:
  Reader(const ConfigNode& node, bool require_all) : node_(node), require_all_(require_all) {}

  void number(const std::string& key, double& target, Range range = {}) const {
    present(key);
    node_.read_double(key, target, range);
  }
  // Converted only when given, so that a default stays bit-exact.
  void angle_deg(const std::string& key, double& target_rad, Range range_deg = {}) const {
    present(key);
    if (!node_.has(key)) {
      node_.mark_used(key);
      return;
    }
    double deg = 0.0;
    node_.read_double(key, deg, range_deg);
    target_rad = math::deg_to_rad(deg);
  }
  void vector3(const std::string& key, std::array<double, 3>& target, Range range = {}) const {
    present(key);
    node_.read_vector(key, target.data(), 3, range);
  }
  void nonzero_vector3(const std::string& key, std::array<double, 3>& target, Range range = {}) const {
    vector3(key, target, range);
    for (double v : target) {
      if (v == 0.0) node_.fail(key, "every element must be non-zero");
    }
  }
  void flag(const std::string& key, bool& target) const {
    present(key);
    node_.read_bool(key, target);
  }
  void count(const std::string& key, int& target, int min, int max) const {
    present(key);
    std::int64_t v = target;
    node_.read_int(key, v, min, max);
    target = static_cast<int>(v);
  }
  void ir_type(const std::string& key, IrType& target) const {
    present(key);
    std::string name(ir_type_name(target));
    node_.read_choice(key, name, {"gp2y0a02yk", "gp2y0a700k0f"});
    target = name == "gp2y0a02yk" ? IrType::kGp2y0a02yk : IrType::kGp2y0a700k0f;
  }
  void static_mode(const std::string& key, StaticMode& target) const {
    present(key);
    std::string name(static_mode_name(target));
    node_.read_choice(key, name, {"auto", "range", "none"});
    target = name == "auto" ? StaticMode::kAuto : (name == "range" ? StaticMode::kRange : StaticMode::kNone);
  }
  std::optional<Reader> section(const std::string& key) const {
    present(key);
    std::optional<ConfigNode> child = node_.optional_child(key);
    if (!child) return std::nullopt;
    if (!child->is_map()) child->fail("", "expected a map of keys");
    return Reader(*child, require_all_);
  }
  void required(const std::string& key) const {
    if (!node_.has(key)) node_.fail(key, "missing required key");
  }
  const ConfigNode& node() const { return node_; }

 private:
  void present(const std::string& key) const {
    if (require_all_) required(key);
  }
  ConfigNode node_;
  bool require_all_;
};

// Scales of the 10-bit counts (App. C: 0.018-0.029 rad/s and about 0.1 m/s^2 per count): up to
// 1 rad/s and 10 m/s^2 per count, so that a full-scale count stays inside sensors.csv's limits.
constexpr double kMaxGyroScale_rad_s_per_count = 1.0;
constexpr double kMaxAccScale_m_s2_per_count = 10.0;

void read_ir_type(const Reader& r, IrTypeParams& t) {
  r.number("a_count_m", t.curve.a_count_m, Range::positive());
  r.number("b_m", t.curve.b_m, Range::between(-1.0, 1.0));
  r.number("min_range_m", t.min_range_m, Range::non_negative());
  r.number("max_range_m", t.max_range_m, Range::positive());
  r.number("update_rate_hz", t.update_rate_hz, Range::rate_hz());
  r.count("max_window", t.max_window, 1, 1000);
  r.count("median_window", t.median_window, 1, 1000);
  r.number("bias_correction_m", t.bias_correction_m, Range::between(-1.0, 1.0));
}

}  // namespace

CalibrationConfig load_calibration_config(const ConfigNode& root, bool require_every_key) {
  CalibrationConfig c;
  const Reader top(root, require_every_key);

  if (auto g = top.section("gyro")) {
    g->nonzero_vector3("scale_rad_s_per_count", c.gyro.scale_rad_s_per_count,
                       Range::between(-kMaxGyroScale_rad_s_per_count, kMaxGyroScale_rad_s_per_count));
    g->vector3("zero_counts", c.gyro.zero_counts, Range::between(0.0, 1023.0));
  }
  if (auto a = top.section("accelerometer")) {
    a->nonzero_vector3("scale_m_s2_per_count", c.accelerometer.scale_m_s2_per_count,
                       Range::between(-kMaxAccScale_m_s2_per_count, kMaxAccScale_m_s2_per_count));
    a->vector3("zero_counts", c.accelerometer.zero_counts, Range::between(0.0, 1023.0));
    a->number("gravity_m_s2", c.accelerometer.gravity_m_s2, Range::between(0.1, 100.0));  // as meta.yaml
  }
  if (auto s = top.section("static_segment")) {
    StaticSegmentConfig& st = c.static_segment;
    s->static_mode("mode", st.mode);
    if (st.mode == StaticMode::kRange) {
      s->required("t_start_s");
      s->required("t_end_s");
    }
    s->number("t_start_s", st.t_start_s, Range::non_negative());
    s->number("t_end_s", st.t_end_s, Range::non_negative());
    s->number("min_duration_s", st.min_duration_s, Range::positive());
    s->number("max_duration_s", st.max_duration_s,
              {0.0, std::numeric_limits<double>::infinity(), true, false, true});
    s->number("gyro_std_max_counts", st.gyro_std_max_counts, Range::positive());
    s->number("acc_std_max_counts", st.acc_std_max_counts,
              {0.0, std::numeric_limits<double>::infinity(), true, false, true});
    s->angle_deg("roll_deg", st.roll_rad, Range::between(-90.0, 90.0));
    s->angle_deg("pitch_deg", st.pitch_rad, Range::between(-90.0, 90.0));
    if (st.mode == StaticMode::kRange && !(st.t_end_s > st.t_start_s)) {
      s->node().fail("t_end_s", "must exceed t_start_s");
    }
    if (st.max_duration_s < st.min_duration_s) s->node().fail("max_duration_s", "must be >= min_duration_s");
  }
  if (auto m = top.section("magnetometer")) {
    MagCalibration& mg = c.magnetometer;
    m->flag("throttle_correction", mg.throttle_correction);
    m->vector3("throttle_poly_x_counts", mg.throttle_poly_counts[0]);
    m->vector3("throttle_poly_y_counts", mg.throttle_poly_counts[1]);
    m->vector3("throttle_poly_z_counts", mg.throttle_poly_counts[2]);
    m->number("throttle_max_age_s", mg.throttle_max_age_s, Range::positive());
    m->number("field_counts", mg.field_counts, {0.0, 32767.0, true, false, false});
  }
  if (auto r = top.section("rc")) {
    r->number("tick_s", c.rc.tick_s, Range::positive());
    r->number("throttle_min_ticks", c.rc.throttle_min_ticks, Range::between(0.0, 65535.0));
    r->number("throttle_span_ticks", c.rc.throttle_span_ticks, {0.0, 65535.0, true, false, false});
    r->number("neutral_ticks", c.rc.neutral_ticks, Range::between(0.0, 65535.0));
    r->number("stick_span_ticks", c.rc.stick_span_ticks, {0.0, 65535.0, true, false, false});
  }
  if (auto b = top.section("battery")) {
    b->number("volts_per_count", c.battery.volts_per_count, Range::positive());
  }
  if (auto ir = top.section("ir")) {
    IrCalibration& i = c.ir;
    if (auto t = ir->section("gp2y0a02yk")) read_ir_type(*t, i.types[0]);
    if (auto t = ir->section("gp2y0a700k0f")) read_ir_type(*t, i.types[1]);
    for (int k = 0; k < 2; ++k) {
      const IrTypeParams& t = i.types[static_cast<std::size_t>(k)];
      const std::string name(ir_type_name(static_cast<IrType>(k)));
      if (!(t.max_range_m > t.min_range_m)) ir->node().fail(name, "max_range_m must exceed min_range_m");
      if (!(t.min_range_m > t.curve.b_m)) ir->node().fail(name, "min_range_m must exceed b_m (the curve's pole)");
    }
    if (auto types = ir->section("types")) {
      for (int k = 0; k < kIrChannelCount; ++k) {
        types->ir_type(std::string(ir_channel_name(static_cast<IrChannel>(k))),
                       i.channel_type[static_cast<std::size_t>(k)]);
      }
    }
    ir->flag("downward_pair", i.downward_pair);
    if (i.downward_pair && i.channel_type[4] == i.channel_type[5]) {
      ir->node().fail("downward_pair", "needs ir.types.z1 and ir.types.z2 of different types (9-1-4)");
    }
    ir->number("fuse_switch_m", i.fuse_switch_m, Range::positive());
    ir->number("max_gap_s", i.max_gap_s, Range::positive());
    ir->flag("lever_arm_correction", i.lever_arm_correction);
    ir->number("offset_x_m", i.offset_x_m, Range::between(0.0, 1.0));
    ir->number("offset_y_m", i.offset_y_m, Range::between(0.0, 1.0));
    ir->number("offset_z_m", i.offset_z_m, Range::between(0.0, 1.0));
  }
  if (auto room = top.section("room")) {
    room->number("x_room_m", c.room.x_room_m, Range::room_m());
    room->number("y_room_m", c.room.y_room_m, Range::room_m());
    room->number("z_room_m", c.room.z_room_m, Range::room_m());
    room->angle_deg("psi_room_deg", c.room.psi_room_rad, Range::between(-360.0, 360.0));
  }
  root.check_unknown_keys();
  try {
    validate(c);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(root.file(), 0, "", e.what());
  }
  return c;
}

CalibrationConfig load_calibration_config_file(const std::string& path, bool require_every_key) {
  return load_calibration_config(ConfigNode::load_file(path), require_every_key);
}

CalibrationConfig load_calibration_config_string(const std::string& text, const std::string& source_name,
                                                 bool require_every_key) {
  return load_calibration_config(ConfigNode::load_string(text, source_name), require_every_key);
}

}  // namespace quadnav::calibration
