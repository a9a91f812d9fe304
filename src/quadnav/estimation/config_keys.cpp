#include "quadnav/estimation/config_keys.hpp"

#include <limits>
#include <numbers>

#include "quadnav/math/rotation.hpp"

namespace quadnav::estimation {
namespace {

using io::ConfigNode;
using io::Range;
constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

void read_filter_engine(const ConfigNode& n, FilterEngine& engine, UkfOptions& ukf) {
  std::string name = engine == FilterEngine::kEkf ? "ekf" : "ukf";
  n.read_choice("engine", name, {"ekf", "ukf"});
  engine = name == "ekf" ? FilterEngine::kEkf : FilterEngine::kUkf;
  if (const auto u = n.optional_child("ukf")) {
    u->read_double("alpha", ukf.alpha, Range::between(1e-4, 1.0));
    u->read_double("beta", ukf.beta, Range::non_negative());
    u->read_double("kappa", ukf.kappa, Range::between(-14.0, 100.0));  // n + kappa > 0 (n = 15)
    u->read_bool("skip_ambiguous", ukf.skip_ambiguous_association);
  }
}

// FullTuning::imu_guard (docs/reliability.md, "Faults"): clipping flags, gaps, non-finite samples.
void read_imu_guard(const ConfigNode& n, ImuGuardConfig& g) {
  n.read_bool("enabled", g.enabled);
  double gyro_deg_s = g.gyro_limit_rad_s / kDeg;
  n.read_double("gyro_limit_deg_s", gyro_deg_s, Range::positive());
  g.gyro_limit_rad_s = gyro_deg_s * kDeg;
  n.read_double("acc_limit_m_s2", g.acc_limit_m_s2, Range::positive());
  n.read_double("limit_fraction", g.limit_fraction, {0.5, 1.0, false, false});
  n.read_double("clipped_gyro_var", g.clipped_gyro_var, Range::variance());
  n.read_double("clipped_acc_var", g.clipped_acc_var, Range::variance());
  n.read_double("gap_periods", g.gap_periods, {1.0, std::numeric_limits<double>::infinity(), false, false, true});
  n.read_double("gap_q_scale", g.gap_q_scale, {1.0, std::numeric_limits<double>::infinity(), false, false, false});
  n.read_double("reject_fraction", g.reject_fraction, {1.0, std::numeric_limits<double>::infinity(), false, false, true});
}

// EstimateConfig::faults: IR plausibility range and the divergence supervisor.
void read_fault_handling(const ConfigNode& n, FaultHandlingConfig& f) {
  const Range any_or_inf{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                         false, false, true};
  n.read_double("ir_min_m", f.ir_min_m, any_or_inf);
  n.read_double("ir_max_m", f.ir_max_m, any_or_inf);
  if (!(f.ir_min_m < f.ir_max_m)) n.fail("ir_max_m", "must be greater than ir_min_m");
  const Range positive_or_inf{0.0, std::numeric_limits<double>::infinity(), true, false, true};
  if (const auto s = n.optional_child("supervisor")) {
    SupervisorConfig& v = f.supervisor;
    s->read_bool("enabled", v.enabled);
    s->read_double("room_margin_m", v.room_margin_m, Range::non_negative());
    s->read_double("nis_window_s", v.nis_window_s, Range::positive());
    s->read_double("nis_hold_s", v.nis_hold_s, Range::non_negative());
    s->read_double("nis_probability", v.nis_probability, {0.5, 1.0, false, true});
    s->read_bool("mag_nis", v.mag_nis);
    s->read_double("min_interval_s", v.min_interval_s, Range::non_negative());
    s->read_double("reinit_window_s", v.reinit_window_s, Range::positive());
    s->read_double("reinit_acc_tolerance_m_s2", v.reinit_acc_tolerance_m_s2, positive_or_inf);
  }
  n.read_double("dead_reckoning_gap_s", f.dead_reckoning_gap_s, positive_or_inf);
  n.read_double("fusion_timeout_s", f.fusion_timeout_s, positive_or_inf);
  n.read_double("mag_fusion_timeout_s", f.mag_fusion_timeout_s, positive_or_inf);
  if (const auto v = n.optional_child("validity")) {
    ValidityConfig& c = f.validity;
    v->read_double("dead_reckoning_limit_s", c.dead_reckoning_limit_s, Range::positive());
    v->read_double("max_position_sigma_m", c.max_position_sigma_m, Range::positive());
    v->read_double("max_velocity_sigma_m_s", c.max_velocity_sigma_m_s, Range::positive());
    double deg = math::rad_to_deg(c.max_attitude_sigma_rad);
    v->read_double("max_attitude_sigma_deg", deg, Range::between(0.0, 180.0));
    if (!(deg > 0.0)) v->fail("max_attitude_sigma_deg", "must be > 0");
    c.max_attitude_sigma_rad = deg * std::numbers::pi / 180.0;
    v->read_double("room_margin_m", c.room_margin_m, Range::non_negative());
    v->read_double("rejection_streak_s", c.rejection_streak_s, Range::positive());
  }
}

}  // namespace quadnav::estimation
