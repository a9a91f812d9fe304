#include "quadnav/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/estimation/config_keys.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {
namespace {

using io::ConfigNode;
using io::Range;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void read_vec3(const ConfigNode& node, const std::string& key, Eigen::Vector3d& v, Range r = {}, double scale = 1.0) {
  double tmp[3] = {v(0) / scale, v(1) / scale, v(2) / scale};
  node.read_vector(key, tmp, 3, r);
  v = Eigen::Vector3d(tmp[0], tmp[1], tmp[2]) * scale;
}

void read_angle_deg(const ConfigNode& node, const std::string& key, double& target_rad, Range r = {}) {
  double deg = target_rad / kDeg;
  node.read_double(key, deg, r);
  target_rad = deg * kDeg;
}

void read_vehicle(const ConfigNode& n, vehicle::VehicleParams& p) {
  std::string model = p.fidelity == vehicle::ModelFidelity::kComplete ? "complete" : "simplified";
  n.read_choice("model", model, {"complete", "simplified"});
  p.fidelity = model == "complete" ? vehicle::ModelFidelity::kComplete : vehicle::ModelFidelity::kSimplified;
  std::string inflow = p.inflow == vehicle::InflowModel::kNominalThrust ? "nominal_thrust" : "hover_weight";
  n.read_choice("inflow", inflow, {"nominal_thrust", "hover_weight"});
  p.inflow = inflow == "nominal_thrust" ? vehicle::InflowModel::kNominalThrust : vehicle::InflowModel::kHoverWeight;
  n.read_bool("ground_effect", p.ground_effect);

  const Range pos = Range::positive();
  const Range nonneg = Range::non_negative();
  const std::pair<const char*, std::pair<double*, Range>> fields[] = {
      {"gravity_m_s2", {&p.gravity_m_s2, nonneg}},
      {"air_density_kg_m3", {&p.air_density_kg_m3, nonneg}},
      {"air_viscosity_Pa_s", {&p.air_viscosity_Pa_s, nonneg}},
      {"arm_length_m", {&p.arm_length_m, pos}},
      {"mass_kg", {&p.mass_kg, pos}},
      {"rotor_height_m", {&p.rotor_height_m, {}}},
      {"volume_m3", {&p.volume_m3, nonneg}},
      {"inertia_xx_kg_m2", {&p.inertia_xx_kg_m2, pos}},
      {"inertia_yy_kg_m2", {&p.inertia_yy_kg_m2, pos}},
      {"inertia_zz_kg_m2", {&p.inertia_zz_kg_m2, pos}},
      {"thrust_factor_N_s2", {&p.thrust_factor_N_s2, pos}},
      {"drag_factor_N_m_s2", {&p.drag_factor_N_m_s2, pos}},
      {"gear_ratio", {&p.gear_ratio, pos}},
      {"rotor_inertia_kg_m2", {&p.rotor_inertia_kg_m2, nonneg}},
      {"rotor_radius_m", {&p.rotor_radius_m, pos}},
      {"blade_chord_m", {&p.blade_chord_m, pos}},
      {"blade_pitch_rad", {&p.blade_pitch_rad, {}}},
      {"blade_twist_rad", {&p.blade_twist_rad, {}}},
      {"lift_slope_per_rad", {&p.lift_slope_per_rad, pos}},
      {"blade_drag_coefficient", {&p.blade_drag_coefficient, nonneg}},
      {"hub_area_m2", {&p.hub_area_m2, nonneg}},
      {"speed_slope_a_omega", {&p.speed_slope_a_omega, {}}},
      {"speed_shift_b_omega", {&p.speed_shift_b_omega, {}}},
      {"drag_coefficient_x", {&p.drag_coefficient_x, nonneg}},
      {"drag_coefficient_y", {&p.drag_coefficient_y, nonneg}},
      {"drag_coefficient_z", {&p.drag_coefficient_z, nonneg}},
      {"drag_area_x_m2", {&p.drag_area_x_m2, nonneg}},
      {"drag_area_y_m2", {&p.drag_area_y_m2, nonneg}},
      {"drag_area_z_m2", {&p.drag_area_z_m2, nonneg}},
      {"motor_torque_constant_N_m_A", {&p.motor_torque_constant_N_m_A, pos}},
      {"motor_resistance_ohm", {&p.motor_resistance_ohm, pos}},
      {"motor_inertia_kg_m2", {&p.motor_inertia_kg_m2, nonneg}},
      {"motor_efficiency", {&p.motor_efficiency, {0.0, 1.0, true, false}}},
      {"motor_voltage_max_V", {&p.motor_voltage_max_V, pos}},
      {"ground_effect_min_height_ratio", {&p.ground_effect_min_height_ratio, pos}},
      {"rotor_fade_speed_rad_s", {&p.rotor_fade_speed_rad_s, nonneg}},
  };
  for (const auto& [key, target] : fields) n.read_double(key, *target.first, target.second);
  std::int64_t blades = p.blade_count;
  n.read_int("blade_count", blades, 1, 16);
  p.blade_count = static_cast<int>(blades);
}

void read_pid(const ConfigNode& parent, const std::string& key, control::PidParams& pid) {
  const auto n = parent.optional_child(key);
  if (!n) return;
  n->read_double("kp", pid.kp);
  n->read_double("ki", pid.ki);
  n->read_double("kd", pid.kd);
  n->read_double("integral_limit", pid.integral_limit, Range::non_negative_or_inf());
  n->read_double("integral_band", pid.integral_band, Range::non_negative_or_inf());
}

void read_controller(const ConfigNode& n, control::ControllerParams& c) {
  read_pid(n, "roll", c.roll);
  read_pid(n, "pitch", c.pitch);
  read_pid(n, "yaw", c.yaw);
  read_pid(n, "x", c.x);
  read_pid(n, "y", c.y);
  read_pid(n, "z", c.z);
  read_angle_deg(n, "tilt_limit_deg", c.tilt_limit_rad, {0.0, 89.0, true, false});
  n.read_double("min_cos_tilt", c.min_cos_tilt, {0.0, 1.0, true, false});
  n.read_double("rotor_speed_min_rad_s", c.mixer.rotor_speed_min_rad_s, Range::non_negative());
  n.read_double("rotor_speed_max_rad_s", c.mixer.rotor_speed_max_rad_s, Range::positive());
  // The position loops' output limits are the tilt limit (per axis).
  c.x.output_min = c.y.output_min = -c.tilt_limit_rad;
  c.x.output_max = c.y.output_max = c.tilt_limit_rad;
}

// controller.on_estimate: the loops flown with fly_on: estimate.
void read_on_estimate(const ConfigNode& n, EstimateControllerOptions& e) {
  n.read_bool("enabled", e.enabled);
  control::EstimateLoops& l = e.loops;
  read_pid(n, "roll", l.roll);
  read_pid(n, "pitch", l.pitch);
  read_pid(n, "yaw", l.yaw);
  read_pid(n, "x", l.x);
  read_pid(n, "y", l.y);
  read_pid(n, "z", l.z);
  if (const auto o = n.optional_child("velocity_observer")) {
    o->read_double("bandwidth_rad_s", l.velocity_observer.bandwidth_rad_s, Range::non_negative());
  }
  n.read_bool("acceleration_feedforward", l.acceleration_feedforward);
  n.read_bool("disturbance_feedforward", l.disturbance_feedforward);
}

void read_channel(const ConfigNode& n, sensors::IrChannel& ch) {
  n.read_double("rate_hz", ch.rate_hz, Range::rate_hz());
  n.read_double("min_range_m", ch.min_range_m, Range::non_negative());
  n.read_double("max_range_m", ch.max_range_m, Range::positive());
  n.read_double("noise_sigma_m", ch.noise_sigma_m, Range::sigma());
  n.read_uint64("phase_us", ch.phase_us);
}

void read_sensor_type(const ConfigNode& n, const std::string& key, sensors::IrChannel& ch) {
  std::string type;
  n.read_choice(key, type, {"", "GP2Y0A02YK", "GP2Y0A700K0F"});
  if (type == "GP2Y0A02YK") ch = sensors::kGp2y0a02yk;
  if (type == "GP2Y0A700K0F") ch = sensors::kGp2y0a700k0f;
}

void read_walk_model(const ConfigNode& n, sensors::BiasWalkModel& m) {
  std::string v = m == sensors::BiasWalkModel::kHeldRate ? "held_rate" : "rate_density";
  n.read_choice("walk_model", v, {"held_rate", "rate_density"});
  m = v == "held_rate" ? sensors::BiasWalkModel::kHeldRate : sensors::BiasWalkModel::kRateDensity;
}

void read_sensors(const ConfigNode& n, sensors::SensorConfig& s) {
  if (const auto g = n.optional_child("gyro")) {
    g->read_bool("enabled", s.gyro.enabled);
    g->read_double("rate_hz", s.gyro.rate_hz, Range::rate_hz());
    g->read_uint64("phase_us", s.gyro.phase_us);
    read_vec3(*g, "initial_bias_rad_s", s.gyro.initial_bias_rad_s);
    read_vec3(*g, "noise_sigma_rad_s", s.gyro.noise_sigma_rad_s, Range::sigma());
    read_vec3(*g, "bias_walk_sigma", s.gyro.bias_walk_sigma, Range::sigma());
    read_walk_model(*g, s.gyro.walk_model);
  }
  if (const auto a = n.optional_child("accelerometer")) {
    a->read_bool("enabled", s.accel.enabled);
    a->read_double("rate_hz", s.accel.rate_hz, Range::rate_hz());
    a->read_uint64("phase_us", s.accel.phase_us);
    read_vec3(*a, "initial_bias_m_s2", s.accel.initial_bias_m_s2);
    read_vec3(*a, "noise_sigma_m_s2", s.accel.noise_sigma_m_s2, Range::sigma());
    read_vec3(*a, "bias_walk_sigma", s.accel.bias_walk_sigma, Range::sigma());
    read_walk_model(*a, s.accel.walk_model);
  }
  if (const auto m = n.optional_child("magnetometer")) {
    m->read_bool("enabled", s.mag.enabled);
    m->read_double("rate_hz", s.mag.rate_hz, Range::rate_hz());
    m->read_uint64("phase_us", s.mag.phase_us);
    read_angle_deg(*m, "inclination_deg", s.mag.inclination_rad, Range::between(-90.0, 90.0));
    read_angle_deg(*m, "declination_deg", s.mag.declination_rad, Range::between(-180.0, 180.0));
    read_vec3(*m, "noise_sigma", s.mag.noise_sigma, Range::sigma());
    m->read_bool("normalise", s.mag.normalise);
  }
  if (const auto ir = n.optional_child("ir")) {
    for (int i = 0; i < math::kIrSensorCount; ++i) {
      const auto sensor = static_cast<math::IrSensor>(i);
      const auto c = ir->optional_child(std::string(math::ir_sensor_name(sensor)));
      if (!c) continue;
      sensors::IrConfig& cfg = s.ir[static_cast<std::size_t>(i)];
      c->read_bool("enabled", cfg.enabled);
      read_sensor_type(*c, "type", cfg.channel);
      read_channel(*c, cfg.channel);
      c->read_bool("fused_pair", cfg.fused_pair);
      if (const auto near = c->optional_child("near")) {
        read_sensor_type(*near, "type", cfg.near_channel);
        read_channel(*near, cfg.near_channel);
      }
      c->read_double("switch_distance_m", cfg.switch_distance_m, Range::positive());
      read_vec3(*c, "offset_body_m", cfg.offset_body_m);
    }
  }
}

void read_initial(const ConfigNode& n, InitialState& init) {
  read_vec3(n, "position_ned_m", init.position_ned_m);
  read_vec3(n, "velocity_body_m_s", init.velocity_body_m_s);
  read_vec3(n, "euler_deg", init.euler_rad, Range::between(-180.0, 180.0), kDeg);
  read_vec3(n, "rate_body_rad_s", init.rate_body_rad_s);
  if (n.has("rotor_speed_rad_s")) {
    double w[4];
    n.read_vector("rotor_speed_rad_s", w, 4, Range::non_negative());
    init.rotor_speed_rad_s = Eigen::Vector4d(w[0], w[1], w[2], w[3]);
  } else {
    n.mark_used("rotor_speed_rad_s");
  }
  if (std::abs(init.euler_rad(1)) >= 89.0 * kDeg) n.fail("euler_deg", "pitch must be inside (-89, 89) deg");
}

void read_estimator(const ConfigNode& n, InLoopEstimatorOptions& e) {
  if (n.has("ir")) {
    std::string text;
    n.read_string("ir", text);  // "X1-X2-Y1" or "X1,X2,Y1" (as `quadnav estimate --ir`)
    try {
      e.ir_mask = estimation::parse_ir_mask(text);
    } catch (const std::invalid_argument& err) {
      n.fail("ir", err.what());
    }
    if (e.ir_mask == 0) n.fail("ir", "at least one IR sensor is needed (X1, X2, Y1, Y2, Z1, Z2)");
  } else {
    n.mark_used("ir");
  }
  if (n.has("profile")) {
    std::string name;
    n.read_choice("profile", name, {"robust", "thesis"});
    set_estimator_profile(e, estimation::parse_profile(name));
  }
  n.read_bool("gate", e.gate);
  n.read_double("init_window_s", e.init_window_s, {0.0, 60.0, true, false});
  if (const auto f = n.optional_child("faults")) estimation::read_fault_handling(*f, e.faults);
  if (const auto g = n.optional_child("imu_guard")) estimation::read_imu_guard(*g, e.imu_guard);
  estimation::read_filter_engine(n, e.engine, e.ukf);
}

sensors::FaultType read_fault_type(const ConfigNode& el) {
  std::string type;
  std::vector<std::string> names;
  for (const auto n : sensors::kFaultTypeNames) names.emplace_back(n);
  if (!el.has("type")) el.fail("type", "missing key (one of ir_dead, ir_stuck, ..., time_jump)");
  el.read_choice("type", type, names);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == type) return static_cast<sensors::FaultType>(i);
  }
  el.fail("type", "unknown fault type");
}

// faults: [{type, sensor, start_s, duration_s, ...}]; only the keys of the entry's type are read,
// so a key that does not apply to it is an unknown-key error.
void read_faults(const ConfigNode& list, std::vector<sensors::Fault>& out) {
  using sensors::FaultType;
  if (!list.is_sequence()) list.fail("", "expected a list of faults {type, start_s, duration_s, ...}");
  out.clear();
  for (const ConfigNode& el : list.elements()) {
    if (!el.is_map()) el.fail("", "expected a map {type, start_s, duration_s, ...}");
    sensors::Fault f;
    f.type = read_fault_type(el);
    f.start_s = el.require_double("start_s", Range::non_negative());
    f.duration_s = el.require_double("duration_s", Range::positive());
    const bool ir = f.type == FaultType::kIrDead || f.type == FaultType::kIrStuck ||
                    f.type == FaultType::kIrSpikes || f.type == FaultType::kIrOutOfRange;
    if (ir) {
      std::string name;
      if (!el.has("sensor")) el.fail("sensor", "missing key: the IR sensor (X1, X2, Y1, Y2, Z1, Z2)");
      el.read_choice("sensor", name, {"X1", "X2", "Y1", "Y2", "Z1", "Z2"});
      for (int i = 0; i < math::kIrSensorCount; ++i) {
        if (math::ir_sensor_name(static_cast<math::IrSensor>(i)) == name) f.ir_sensor = i;
      }
    }
    switch (f.type) {
      case FaultType::kIrStuck:
        if (el.has("value_m")) f.value_m = el.require_double("value_m");
        break;
      case FaultType::kIrOutOfRange: f.value_m = el.require_double("value_m"); break;
      case FaultType::kIrSpikes:
        el.read_double("probability", f.probability, Range::between(0.0, 1.0));
        el.read_double("size_m", f.size_m);
        break;
      case FaultType::kMagThrottle:
      case FaultType::kMagMagnet:
        if (!el.has("field_body")) el.fail("field_body", "missing key: the added field [x, y, z] (earth-field units)");
        read_vec3(el, "field_body", f.field_body);
        break;
      case FaultType::kGyroSaturation: f.limit = el.require_double("limit_deg_s", Range::positive()) * kDeg; break;
      case FaultType::kAccClipping: f.limit = el.require_double("limit_g", Range::positive()) * sensors::kGravity_m_s2; break;
      case FaultType::kImuDrop: el.read_double("probability", f.probability, Range::between(0.0, 1.0)); break;
      case FaultType::kTimeJump: f.jump_s = el.require_double("jump_s"); break;
      case FaultType::kIrDead: break;
    }
    out.push_back(f);
  }
}

void read_sensor_limits(const ConfigNode& n, sensors::SensorLimits& l) {
  n.read_bool("enabled", l.enabled);
  double deg_s = l.gyro_limit_rad_s / kDeg;
  n.read_double("gyro_limit_deg_s", deg_s, Range::positive());
  l.gyro_limit_rad_s = deg_s * kDeg;
  double g = l.acc_limit_m_s2 / sensors::kGravity_m_s2;
  n.read_double("acc_limit_g", g, Range::positive());
  l.acc_limit_m_s2 = g * sensors::kGravity_m_s2;
}

std::vector<control::Waypoint> read_waypoints(const ConfigNode& traj, const math::Room& room) {
  const ConfigNode list = traj.child("waypoints");
  if (!list.is_sequence()) list.fail("", "expected a list of waypoints");
  std::vector<control::Waypoint> wps;
  double last_t = -1.0;
  for (const ConfigNode& el : list.elements()) {
    if (!el.is_map()) el.fail("", "expected a map {t_s, x_m, y_m, z_m, psi_deg}");
    control::Waypoint w;
    w.t_s = el.require_double("t_s", Range::non_negative());
    w.position_ned_m = {el.require_double("x_m"), el.require_double("y_m"), el.require_double("z_m")};
    double psi_deg = 0.0;
    el.read_double("psi_deg", psi_deg, Range::between(-360.0, 360.0));
    w.psi_rad = psi_deg * kDeg;
    if (!wps.empty() && !(w.t_s > last_t)) el.fail("t_s", "waypoint times must increase strictly");
    if (!math::contains(room, w.position_ned_m)) {
      el.fail("", "waypoint (" + std::to_string(w.position_ned_m(0)) + ", " + std::to_string(w.position_ned_m(1)) +
                      ", " + std::to_string(w.position_ned_m(2)) + ") m is outside the room [0, " +
                      std::to_string(room.x_room_m) + "] x [0, " + std::to_string(room.y_room_m) + "] x [-" +
                      std::to_string(room.z_room_m) + ", 0] m");
    }
    last_t = w.t_s;
    wps.push_back(w);
  }
  if (wps.empty()) list.fail("", "at least one waypoint is needed");
  return wps;
}

void read_room(const ConfigNode& r, math::Room& room) {
  r.read_double("x_room_m", room.x_room_m, Range::room_m());
  r.read_double("y_room_m", room.y_room_m, Range::room_m());
  r.read_double("z_room_m", room.z_room_m, Range::room_m());
  read_angle_deg(r, "psi_room_deg", room.psi_room_rad, Range::between(-360.0, 360.0));
}

Scenario parse(const ConfigNode& root, const std::string& source) {
  Scenario s = default_scenario();
  s.source = source;
  root.read_string("name", s.name);
  s.duration_s = root.require_double("duration_s", Range::positive());
  root.read_uint64("seed", s.seed);
  if (const auto r = root.optional_child("rates")) {
    r->read_double("physics_hz", s.rates.physics_hz, {1.0, 1e6, false, false});
    r->read_double("controller_hz", s.rates.controller_hz, {0.1, 1e6, false, false});
    r->read_double("log_hz", s.rates.log_hz, {0.1, 1e6, false, false});
  }
  if (const auto r = root.optional_child("room")) read_room(*r, s.room);
  if (const auto v = root.optional_child("vehicle")) read_vehicle(*v, s.vehicle);
  if (const auto c = root.optional_child("controller")) {
    read_controller(*c, s.controller);
    c->read_bool("use_model_hover_factors", s.controller_uses_model_hover_factors);
    if (const auto e = c->optional_child("on_estimate")) read_on_estimate(*e, s.controller_on_estimate);
  }
  if (const auto i = root.optional_child("initial")) read_initial(*i, s.initial);
  if (const auto sn = root.optional_child("sensors")) read_sensors(*sn, s.sensors);
  s.sensors.room = s.room;
  {
    const ConfigNode traj = root.child("trajectory");
    std::string mode = "interpolated";
    traj.read_choice("mode", mode, {"interpolated", "discrete", "minimum_jerk"});
    s.trajectory_mode = mode == "interpolated" ? control::TrajectoryMode::kInterpolated
                        : mode == "discrete"   ? control::TrajectoryMode::kDiscrete
                                               : control::TrajectoryMode::kMinimumJerk;
    s.waypoints = read_waypoints(traj, s.room);
  }
  if (const auto d = root.optional_child("disturbances")) {
    s.disturbances.clear();
    for (const ConfigNode& el : d->elements()) {
      // Seconds at the edge, whole microseconds inside (math/time.hpp), converted once here.
      Disturbance dist;
      dist.start_us = math::to_microseconds(el.require_double("start_s", Range::between(0.0, math::kMaxTime_s)));
      const double duration_s = el.require_double("duration_s", {0.0, math::kMaxTime_s, true, false, false});
      dist.duration_us = math::duration_us(duration_s);
      if (dist.duration_us == 0) el.fail("duration_s", "must be at least 1 us (0.000001 s)");
      read_vec3(el, "force_body_N", dist.wrench.force_body_N);
      read_vec3(el, "torque_body_Nm", dist.wrench.torque_body_Nm);
      s.disturbances.push_back(dist);
    }
  }
  if (const auto t = root.optional_child("telemetry")) {
    t->read_bool("raw_bin", s.telemetry.raw_bin);
    t->read_double("byte_error_rate", s.telemetry.byte_error_rate, Range::between(0.0, 1.0));
    t->read_double("ir_interference_p", s.telemetry.ir_interference_p, Range::between(0.0, 1.0));
    t->read_choice("downlink_check", s.telemetry.downlink_check, {"none", "crc7"});
  }
  {
    std::string fly_on = s.fly_on == FlyOn::kTruth ? "truth" : "estimate";
    root.read_choice("fly_on", fly_on, {"truth", "estimate"});
    s.fly_on = fly_on == "truth" ? FlyOn::kTruth : FlyOn::kEstimate;
  }
  if (const auto e = root.optional_child("estimator")) read_estimator(*e, s.estimator);
  if (const auto l = root.optional_child("sensor_limits")) read_sensor_limits(*l, s.faults.limits);
  if (const auto f = root.optional_child("faults")) read_faults(*f, s.faults.faults);
  root.check_unknown_keys();
  if (!math::contains(s.room, s.initial.position_ned_m)) {
    const auto i = root.optional_child("initial");
    if (i) i->fail("position_ned_m", "the initial position is outside the room");
    root.fail("initial", "the default initial position is outside this room");
  }
  try {
    validate(s);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(source, 0, "", e.what());
  }
  return s;
}

}  // namespace

void set_estimator_profile(InLoopEstimatorOptions& e, estimation::Profile p) {
  e.profile = p;
  estimation::FullTuning gates = estimation::profile_tuning(p);
  e.gate = gates.mag_gate.enabled;
  estimation::apply_profile(p, gates, e.faults);
}

Scenario default_scenario() {
  Scenario s;
  s.initial.position_ned_m = {1.5, 1.5, -0.3};
  // t_s, x, y, z (NED: z = -height), psi
  const double kWaypoints[][5] = {
      {0.0, 1.5, 1.5, -0.3, 0.0},    // on the spot, 0.3 m above the floor
      {6.0, 1.5, 1.5, -1.5, 0.0},    // take-off to 1.5 m
      {16.0, 2.6, 1.5, -1.5, 0.0},   // along x
      {26.0, 2.6, 2.6, -2.0, 20.0},  // along y, climbing to 2 m, yawing 20 deg
      {36.0, 1.5, 2.6, -2.0, 20.0},  // back along x
      {46.0, 1.5, 1.5, -1.5, 0.0},   // back along y to the start, descending, yaw back
      {56.0, 1.5, 1.5, -0.3, 0.0},   // land back to 0.3 m
  };
  s.waypoints.clear();
  for (const auto& w : kWaypoints) {
    s.waypoints.push_back({w[0], Eigen::Vector3d(w[1], w[2], w[3]), w[4] * kDeg});
  }
  s.duration_s = 60.0;
  return s;
}

void validate(const Scenario& s) {
  s.vehicle.validate();
  control::validate(s.controller);
  try {
    control::validate(control::with_loops(s.controller, s.controller_on_estimate.loops));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("controller.on_estimate (flown with controller's limits): ") + e.what());
  }
  try {
    control::validate(controller_params_for(s));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("the vehicle with its controller, as flown: ") + e.what());
  }
  sensors::validate(s.sensors);
  if (!(s.duration_s > 0.0) || !std::isfinite(s.duration_s)) throw std::invalid_argument("duration_s must be > 0");
  if (!(s.rates.physics_hz > 0.0) || !(s.rates.controller_hz > 0.0) || !(s.rates.log_hz > 0.0)) {
    throw std::invalid_argument("rates must be > 0");
  }
  if (s.rates.controller_hz > s.rates.physics_hz) {
    throw std::invalid_argument("rates.controller_hz must not exceed rates.physics_hz");
  }
  if (!(s.telemetry.byte_error_rate >= 0.0 && s.telemetry.byte_error_rate <= 1.0)) {
    throw std::invalid_argument("telemetry.byte_error_rate must lie in [0, 1]");
  }
  if (!(s.telemetry.ir_interference_p >= 0.0 && s.telemetry.ir_interference_p <= 1.0)) {
    throw std::invalid_argument("telemetry.ir_interference_p must lie in [0, 1]");
  }
  if (s.estimator.ir_mask == 0 || s.estimator.ir_mask > 0x3F) {
    throw std::invalid_argument("estimator.ir must name at least one of X1, X2, Y1, Y2, Z1, Z2");
  }
  if (!(s.estimator.init_window_s > 0.0 && s.estimator.init_window_s <= 60.0)) {
    throw std::invalid_argument("estimator.init_window_s must lie in (0, 60] s");
  }
  if (s.fly_on == FlyOn::kEstimate &&
      std::abs(math::rad_to_deg(s.sensors.mag.inclination_rad)) > io::limits::kMaxInclination_deg) {
    // The in-loop filter takes its heading from this field (yaw_from_mag): a vertical one has none.
    throw std::invalid_argument("sensors.magnetometer.inclination_deg: " +
                                io::format_double(math::rad_to_deg(s.sensors.mag.inclination_rad)) +
                                " deg leaves no horizontal field, and fly_on: estimate takes its heading from it "
                                "(at most +-89.9 deg)");
  }
  sensors::validate(s.faults);
  validate(s.disturbances);
  if (s.waypoints.empty()) throw std::invalid_argument("at least one waypoint is needed");
  for (const auto& w : s.waypoints) {
    if (!math::contains(s.room, w.position_ned_m)) throw std::invalid_argument("a waypoint is outside the room");
  }
  control::Trajectory check(s.waypoints, s.trajectory_mode);  // throws on bad times/values
  (void)check;
}

Scenario load_scenario(const std::string& path) { return parse(ConfigNode::load_file(path), path); }

SensorSetup default_sensor_setup() {
  const Scenario defaults = default_scenario();
  return {std::nullopt, defaults.sensors, defaults.seed};
}

SensorSetup load_sensor_setup(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  const Scenario defaults = default_scenario();
  SensorSetup s = default_sensor_setup();
  root.read_uint64("seed", s.seed);
  if (const auto r = root.optional_child("room")) {
    s.room = defaults.room;
    read_room(*r, *s.room);
  }
  if (const auto sn = root.optional_child("sensors")) read_sensors(*sn, s.sensors);
  s.sensors.room = s.room.value_or(defaults.room);
  root.check_unknown_keys();
  try {
    sensors::validate(s.sensors);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(path, 0, "sensors", e.what());
  }
  return s;
}

Scenario load_scenario_string(const std::string& yaml, const std::string& source_name) {
  return parse(ConfigNode::load_string(yaml, source_name), source_name);
}

records::LogMetadata log_metadata(const Scenario& scenario, const std::string& tool) {
  records::LogMetadata m;
  m.source.tool = tool;
  m.source.version = records::quadnav_version();
  m.source.description = scenario.name;
  if (scenario.source != "built-in") m.source.inputs.push_back(scenario.source);
  m.source.seed = scenario.seed;
  m.gravity_m_s2 = scenario.vehicle.gravity_m_s2;
  sensors::describe(scenario.sensors, m);
  if (scenario.faults.limits.enabled) {
    if (m.gyro.rate_hz) m.gyro.full_scale = scenario.faults.limits.gyro_limit_rad_s;
    if (m.accelerometer.rate_hz) m.accelerometer.full_scale = scenario.faults.limits.acc_limit_m_s2;
  }
  return m;
}

}  // namespace quadnav::sim
