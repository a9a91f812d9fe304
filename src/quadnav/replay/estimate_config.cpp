#include <cmath>
#include <limits>
#include <optional>

#include "quadnav/io/config.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/estimation/config_keys.hpp"
#include "quadnav/replay/estimate.hpp"

namespace quadnav::replay {
namespace {

using io::ConfigNode;
using io::Range;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

void read_vec3(const ConfigNode& n, const std::string& key, Eigen::Vector3d& v, Range r = {}) {
  double t[3] = {v(0), v(1), v(2)};
  n.read_vector(key, t, 3, r);
  v = {t[0], t[1], t[2]};
}

void read_ekf(const ConfigNode& n, estimation::EkfOptions& o) {
  std::string integ = o.integrator == estimation::Integrator::kEuler ? "euler" : "rk4";
  n.read_choice("integrator", integ, {"euler", "rk4"});
  o.integrator = integ == "euler" ? estimation::Integrator::kEuler : estimation::Integrator::kRk4;
  std::string disc = o.discretisation == estimation::Discretisation::kVanLoan ? "van_loan" : "thesis";
  n.read_choice("discretisation", disc, {"van_loan", "thesis"});
  o.discretisation = disc == "van_loan" ? estimation::Discretisation::kVanLoan : estimation::Discretisation::kThesis;
}

// Where the config gave the setup keys a log's metadata also describes (replay/setup.hpp).
void remember_keys(const ConfigNode& n, std::initializer_list<const char*> keys, EstimateConfig& c) {
  for (const char* k : keys) {
    if (n.has(k)) c.setup_keys[n.path() + "." + k] = KeyOrigin{n.file(), n.child_line(k)};
  }
}

}  // namespace

EstimateConfig estimate_config_for(estimation::Profile p) {
  EstimateConfig c;
  c.profile = p;
  estimation::apply_profile(p, c.full_tuning, c.faults);
  estimation::apply_profile(p, c.ahrs_tuning);
  return c;
}

EstimateConfig load_estimate_config(const std::string& path, EstimateConfig c) {
  const ConfigNode root = ConfigNode::load_file(path);
  if (root.has("profile")) {
    std::string name;
    root.read_choice("profile", name, {"robust", "thesis"});
    c.profile = estimation::parse_profile(name);
    estimation::apply_profile(c.profile, c.full_tuning, c.faults);
    estimation::apply_profile(c.profile, c.ahrs_tuning);
  }
  std::optional<ConfigNode> norm_check;  // ahrs.mag_disturbance, if given
  if (const auto r = root.optional_child("room")) {
    math::Room& room = c.full_setup.room;
    r->read_double("x_room_m", room.x_room_m, Range::room_m());
    r->read_double("y_room_m", room.y_room_m, Range::room_m());
    r->read_double("z_room_m", room.z_room_m, Range::room_m());
    double psi = room.psi_room_rad / kDeg;
    r->read_double("psi_room_deg", psi, Range::between(-360, 360));
    room.psi_room_rad = psi * kDeg;
    c.ahrs_setup.room = room;
    remember_keys(*r, {"x_room_m", "y_room_m", "z_room_m", "psi_room_deg"}, c);
  }
  if (const auto m = root.optional_child("magnetometer")) {
    double inc = c.full_setup.mag_inclination_rad / kDeg, dec = c.full_setup.mag_declination_rad / kDeg;
    m->read_double("inclination_deg", inc, Range::between(-io::limits::kMaxInclination_deg, io::limits::kMaxInclination_deg));
    m->read_double("declination_deg", dec, Range::between(-180, 180));
    c.full_setup.mag_inclination_rad = c.ahrs_setup.mag_inclination_rad = inc * kDeg;
    c.full_setup.mag_declination_rad = c.ahrs_setup.mag_declination_rad = dec * kDeg;
    if (m->has("reference_ned")) {
      Eigen::Vector3d ref(0, 0, 0);
      read_vec3(*m, "reference_ned", ref);
      if (!(ref.norm() > 0)) m->fail("reference_ned", "must not be zero");
      if (!(std::hypot(ref.x(), ref.y()) >= 1e-6 * ref.norm())) {
        m->fail("reference_ned", "has no horizontal component: the magnetometer would give no heading");
      }
      c.full_setup.mag_reference_ned = c.ahrs_setup.mag_reference_ned = ref.normalized();
    } else {
      m->mark_used("reference_ned");
    }
    remember_keys(*m, {"inclination_deg", "declination_deg", "reference_ned"}, c);
    m->read_bool("estimate_reference", c.estimate_mag_reference);
    if (m->has("reference_norm")) {
      double norm = 0.0;
      m->read_double("reference_norm", norm, Range::positive());
      c.ahrs_setup.mag_reference_norm = norm;
    } else {
      m->mark_used("reference_norm");
    }
  }
  root.read_double("init_window_s", c.init_window_s, Range::non_negative());
  root.read_double("score_after_s", c.score_after_s, Range::non_negative());
  root.read_bool("init_gyro_bias_from_window", c.init_gyro_bias_from_window);
  root.read_double("init_max_rate_rad_s", c.init_max_rate_rad_s, Range::non_negative_or_inf());
  std::string hold = c.gyro_hold == GyroHold::kPrevious ? "previous" : "current";
  root.read_choice("gyro_hold", hold, {"previous", "current"});
  c.gyro_hold = hold == "previous" ? GyroHold::kPrevious : GyroHold::kCurrent;
  root.read_double("imu_delay_s", c.imu_delay_s, Range::between(-1.0, 1.0));
  if (const auto a = root.optional_child("ahrs")) {
    auto& t = c.ahrs_tuning;
    read_vec3(*a, "gyro_noise_var", t.gyro_noise_var, Range::variance());
    read_vec3(*a, "gyro_bias_walk_var", t.gyro_bias_walk_var, Range::variance());
    read_vec3(*a, "acc_var", t.acc_var, Range::positive_variance());
    read_vec3(*a, "mag_var", t.mag_var, Range::positive_variance());
    a->read_double("q_sample_period_s", t.q_sample_period_s, Range::positive());
    std::string form = t.formulation == estimation::AhrsFormulation::kMekf ? "mekf" : "euler";
    a->read_choice("formulation", form, {"euler", "mekf"});
    t.formulation = form == "mekf" ? estimation::AhrsFormulation::kMekf : estimation::AhrsFormulation::kEuler;
    a->read_double("gyro_scale_sigma", t.gyro_scale_sigma, Range::non_negative());
    a->read_double("accel_lowpass_tau_s", t.accel_lowpass_tau_s, Range::non_negative());
    a->read_double("initial_sigma_gyro_bias_rad_s", t.initial_sigma_gyro_bias_rad_s, Range::positive());
    bool gate = t.accel_gate.enabled && t.mag_gate.enabled;
    a->read_bool("gate", gate);
    t.accel_gate.enabled = t.mag_gate.enabled = gate;
    a->read_double("gate_probability", t.accel_gate.probability, {0.5, 1.0, false, true});
    t.mag_gate.probability = t.accel_gate.probability;
    if (const auto e = a->optional_child("ekf")) read_ekf(*e, t.ekf);
    if (const auto am = a->optional_child("accel_motion")) {
      auto& o = t.accel_motion;
      am->read_bool("enabled", o.enabled);
      am->read_double("norm_gain", o.norm_gain, Range::non_negative());
      am->read_double("rate_gain_m_s2_per_rad_s", o.rate_gain_m_s2_per_rad_s, Range::non_negative());
      am->read_double("reject_norm_m_s2", o.reject_norm_m_s2, {0.0, std::numeric_limits<double>::infinity(), true, false, true});
      bool g = t.accel_gate.enabled;
      am->read_bool("gate", g);
      t.accel_gate.enabled = g;
      am->read_double("gate_probability", t.accel_gate.probability, {0.5, 1.0, false, true});
    }
    if (const auto md = a->optional_child("mag_disturbance")) {
      norm_check = md;
      auto& o = t.mag_disturbance;
      md->read_bool("heading_only", o.heading_only);
      md->read_double("heading_var_rad2", o.heading_var_rad2, Range::positive_variance());
      md->read_double("norm_tolerance", o.norm_tolerance, {0.0, std::numeric_limits<double>::infinity(), true, false, true});
      double dip_deg = o.dip_tolerance_rad / kDeg;
      md->read_double("dip_tolerance_deg", dip_deg, {0.0, std::numeric_limits<double>::infinity(), true, false, true});
      o.dip_tolerance_rad = dip_deg * kDeg;
      md->read_double("recovery_s", o.recovery_s, Range::non_negative());
      bool g = t.mag_gate.enabled;
      md->read_bool("gate", g);
      t.mag_gate.enabled = g;
      md->read_double("gate_probability", t.mag_gate.probability, {0.5, 1.0, false, true});
    }
    if (const auto rd = a->optional_child("rest")) {
      auto& o = t.rest;
      rd->read_bool("enabled", o.enabled);
      rd->read_double("gyro_threshold_rad_s", o.gyro_threshold_rad_s, Range::positive());
      rd->read_double("acc_threshold_m_s2", o.acc_threshold_m_s2, Range::positive());
      rd->read_double("min_duration_s", o.min_duration_s, Range::non_negative());
      read_vec3(*rd, "rate_var", o.rate_var, Range::positive_variance());
    }
  }
  if (const auto f = root.optional_child("full")) {
    auto& t = c.full_tuning;
    read_vec3(*f, "gyro_noise_var", t.gyro_noise_var, Range::variance());
    read_vec3(*f, "gyro_bias_walk_var", t.gyro_bias_walk_var, Range::variance());
    read_vec3(*f, "acc_noise_var", t.acc_noise_var, Range::variance());
    read_vec3(*f, "acc_bias_walk_var", t.acc_bias_walk_var, Range::variance());
    f->read_double("q_sample_period_s", t.q_sample_period_s, Range::positive());
    read_vec3(*f, "mag_var", t.mag_var, Range::positive_variance());
    double ir_var = t.ir_var_m2[0];
    f->read_double("ir_var_m2", ir_var, Range::positive_variance());
    t.ir_var_m2.fill(ir_var);
    std::string form = t.ir_form == estimation::IrModelForm::kExact ? "exact" : "small_angle";
    f->read_choice("ir_form", form, {"exact", "small_angle"});
    t.ir_form = form == "exact" ? estimation::IrModelForm::kExact : estimation::IrModelForm::kSmallAngle;
    std::string formulation = t.formulation == estimation::FullFormulation::kMekf ? "mekf" : "euler";
    f->read_choice("formulation", formulation, {"euler", "mekf"});
    t.formulation = formulation == "mekf" ? estimation::FullFormulation::kMekf : estimation::FullFormulation::kEuler;
    f->read_bool("mag_heading_only", t.mag_heading_only);
    f->read_double("mag_heading_var_rad2", t.mag_heading_var_rad2, Range::positive_variance());
    f->read_double("gyro_scale_sigma", t.gyro_scale_sigma, Range::non_negative());
    f->read_double("acc_scale_sigma", t.acc_scale_sigma, Range::non_negative());
    bool gate = t.mag_gate.enabled;
    f->read_bool("gate", gate);
    t.mag_gate.enabled = gate;
    for (auto& g : t.ir_gates) g.enabled = gate;
    double p = t.mag_gate.probability;
    f->read_double("gate_probability", p, {0.5, 1.0, false, true});
    t.mag_gate.probability = p;
    for (auto& g : t.ir_gates) g.probability = p;
    if (const auto e = f->optional_child("ekf")) read_ekf(*e, t.ekf);
    estimation::read_filter_engine(*f, t.engine, t.ukf);
    // Combinations FullFilter refuses, named here with their key and line (either engine runs
    // either formulation; docs/estimation.md, "Unscented error-state full filter").
    if (t.formulation == estimation::FullFormulation::kMekf && t.ir_form != estimation::IrModelForm::kExact) {
      f->fail(f->has("ir_form") ? "ir_form" : "formulation",
              "formulation mekf needs ir_form exact (the small-angle form (6-34) is written in Euler angles)");
    }
    if (t.formulation == estimation::FullFormulation::kEuler && t.mag_heading_only) {
      f->fail(f->has("mag_heading_only") ? "mag_heading_only" : "formulation",
              "mag_heading_only is an option of formulation mekf");
    }
    if (const auto g = f->optional_child("imu_guard")) {
      estimation::read_imu_guard(*g, t.imu_guard);
      remember_keys(*g, {"gyro_limit_deg_s", "acc_limit_m_s2"}, c);
    }
  }
  if (const auto fh = root.optional_child("faults")) estimation::read_fault_handling(*fh, c.faults);
  root.check_unknown_keys();
  // The AHRS's norm check compares with a norm: the config's, or the init window's.
  if (norm_check && c.filter == FilterKind::kAhrs && std::isfinite(c.ahrs_tuning.mag_disturbance.norm_tolerance) &&
      !c.ahrs_setup.mag_reference_norm && !c.estimate_mag_reference) {
    norm_check->fail("norm_tolerance",
                     "needs the undisturbed field's norm: give magnetometer.reference_norm, or "
                     "magnetometer.estimate_reference: true to take it from the init window");
  }
  return c;
}

}  // namespace quadnav::replay
