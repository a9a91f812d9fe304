#include "quadnav/hil/onboard_flight.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/onboard/controller.hpp"
#include "quadnav/sensors/imu.hpp"
#include "quadnav/sensors/ir_range.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "quadnav/vehicle/rotor.hpp"

namespace quadnav::hil {
namespace {

namespace host = onboard::host;
using onboard::Input;

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

// Generator streams of the scenario seed, one per sensor.
enum SensorStream : std::uint64_t { kGyroStream = 0, kAccStream = 1, kMagStream = 2, kIrStream = 3 };

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("OnboardFlightConfig." + field + " " + what);
}

void require_finite(const Eigen::Vector3d& v, const std::string& field) {
  if (!v.allFinite()) fail(field, "must be finite");
}

void require_sigma(const Eigen::Vector3d& v, const std::string& field) {
  if (!v.allFinite() || (v.array() < 0.0).any()) fail(field, "must be finite and >= 0");
}

void require_positive(double v, const std::string& field) {
  if (!std::isfinite(v) || !(v > 0.0)) fail(field, "must be finite and > 0 (got " + std::to_string(v) + ")");
}

const char* param_status_name(onboard::ParamStatus s) {
  switch (s) {
    case onboard::ParamStatus::ok: return "ok";
    case onboard::ParamStatus::bad_angle_limit: return "bad_angle_limit";
    case onboard::ParamStatus::bad_angle_gain: return "bad_angle_gain";
    case onboard::ParamStatus::bad_bias_gain: return "bad_bias_gain";
    case onboard::ParamStatus::bad_bias_limit: return "bad_bias_limit";
    case onboard::ParamStatus::bad_rc_range: return "bad_rc_range";
    case onboard::ParamStatus::bad_pwm_range: return "bad_pwm_range";
    case onboard::ParamStatus::bad_setpoint_limit: return "bad_setpoint_limit";
  }
  return "?";
}

std::int16_t sat16_from_double(double v) {
  const double r = std::nearbyint(v);
  return static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
}

std::uint16_t adc_clip_u16(double counts) {
  const double r = std::nearbyint(counts);
  return static_cast<std::uint16_t>(std::clamp(r, 0.0, 1023.0));
}

bool on_rail(std::uint16_t counts) { return counts == 0 || counts == 1023; }

// The App. C gyro scales, x y z [rad/s per count].
std::array<double, 3> gyro_scales(const host::AppCScale& s) {
  return {s.gyro_x_rad_s_per_count, s.gyro_y_rad_s_per_count, s.gyro_z_rad_s_per_count};
}

// One sensors::BiasedAxis per channel; the onboard walk is a rate density (docs/onboard.md).
std::array<sensors::BiasedAxis, 3> imu_axes(const Eigen::Vector3d& bias, const Eigen::Vector3d& noise_sigma,
                                            const Eigen::Vector3d& walk_sigma) {
  auto axis = [&](int k) { return sensors::BiasedAxis(bias(k), noise_sigma(k), walk_sigma(k), sensors::BiasWalkModel::kRateDensity); };
  return {axis(0), axis(1), axis(2)};
}

// One reading of a gyro or accelerometer channel (sensors::BiasedAxis). The bias walks over the
// time since this channel's last reading (rate density: Var grows as sigma^2 t, whatever the
// sampling). A walk that is off draws nothing, so that with the default errors each reading draws
// exactly one normal (the streams of docs/onboard.md's figures).
double read_axis(sensors::BiasedAxis& axis, std::uint64_t& walked_to_us, double truth, std::uint64_t time_us,
                 sensors::Generator& gen) {
  if (axis.walks() && time_us > walked_to_us) axis.walk(math::to_seconds(time_us - walked_to_us), gen);
  walked_to_us = std::max(walked_to_us, time_us);
  return axis.read(truth, gen);  // (5-2), (5-5): truth + bias + noise
}

}  // namespace

void OnboardFlightConfig::validate() const {
  if (physics_period_us == 0) fail("physics_period_us", "must be > 0");
  vehicle.validate();
  require_finite(initial.position_ned_m, "initial.position_ned_m");
  require_finite(initial.velocity_body_m_s, "initial.velocity_body_m_s");
  require_finite(initial.euler_rad, "initial.euler_rad");
  require_finite(initial.rate_body_rad_s, "initial.rate_body_rad_s");
  const bool moving = (initial.rate_body_rad_s.array() != 0.0).any() ||
                      (initial.velocity_body_m_s.array() != 0.0).any();
  if (release_us > 0 && moving) {
    fail("initial", "rate and velocity must be 0 while the vehicle is held (release_us > 0); "
                    "set release_us = 0 to start in motion");
  }
  if (timing.adc_conversion_us_num == 0 || timing.adc_conversion_us_den == 0) {
    fail("timing.adc_conversion_us_num/den", "must be > 0");
  }
  if (timing.rc_period_us == 0) fail("timing.rc_period_us", "must be > 0");
  if (timing.mag_axis_period_us == 0) fail("timing.mag_axis_period_us", "must be > 0");
  if (timing.downlink_period_us == 0) fail("timing.downlink_period_us", "must be > 0");
  require_positive(scale.gyro_x_rad_s_per_count, "scale.gyro_x_rad_s_per_count");
  require_positive(scale.gyro_y_rad_s_per_count, "scale.gyro_y_rad_s_per_count");
  require_positive(scale.gyro_z_rad_s_per_count, "scale.gyro_z_rad_s_per_count");
  require_positive(scale.acc_m_s2_per_count, "scale.acc_m_s2_per_count");
  require_positive(scale.gravity_m_s2, "scale.gravity_m_s2");
  require_positive(scale.filter_dt_s, "scale.filter_dt_s");
  for (int k = 0; k < 3; ++k) {
    if (gyro_null_counts[static_cast<std::size_t>(k)] > 1023) fail("gyro_null_counts", "must be <= 1023");
    if (acc_null_counts[static_cast<std::size_t>(k)] > 1023) fail("acc_null_counts", "must be <= 1023");
  }
  require_sigma(errors.gyro_noise_sigma_rad_s, "errors.gyro_noise_sigma_rad_s");
  require_finite(errors.gyro_bias_rad_s, "errors.gyro_bias_rad_s");
  require_sigma(errors.gyro_bias_walk_rad_s_sqrt_s, "errors.gyro_bias_walk_rad_s_sqrt_s");
  require_sigma(errors.acc_noise_sigma_m_s2, "errors.acc_noise_sigma_m_s2");
  require_finite(errors.acc_bias_m_s2, "errors.acc_bias_m_s2");
  require_sigma(errors.acc_bias_walk_m_s2_sqrt_s, "errors.acc_bias_walk_m_s2_sqrt_s");
  require_sigma(errors.mag_noise_sigma, "errors.mag_noise_sigma");
  if (!std::isfinite(errors.ir_noise_sigma_m) || errors.ir_noise_sigma_m < 0.0) {
    fail("errors.ir_noise_sigma_m", "must be finite and >= 0");
  }
  require_positive(mag.magnitude_counts, "mag.magnitude_counts");
  if (mag.magnitude_counts > 32767.0) fail("mag.magnitude_counts", "must be <= 32767 (16-bit counts)");
  if (!std::isfinite(mag.inclination_rad)) fail("mag.inclination_rad", "must be finite");
  if (!std::isfinite(mag.declination_rad)) fail("mag.declination_rad", "must be finite");
  for (const IrAdcCurve& c : ir_curves) {
    require_positive(c.a_count_m, "ir_curves[].a_count_m");
    if (!std::isfinite(c.b_m)) fail("ir_curves[].b_m", "must be finite");
    if (!std::isfinite(c.min_range_m) || c.min_range_m < 0.0 || !(c.max_range_m > c.min_range_m)) {
      fail("ir_curves[].min_range_m/max_range_m", "must be finite with 0 <= min < max");
    }
  }
  require_positive(battery_V, "battery_V");
  require_positive(battery_volts_per_count, "battery_volts_per_count");
  if (!std::isfinite(yaw_setpoint_rad)) fail("yaw_setpoint_rad", "must be finite");
  if (std::isinf(height_setpoint_z_ned_m)) fail("height_setpoint_z_ned_m", "must be finite or NaN");
  if (height_feedback && onboard.control.gains.height_q8 == 0 &&
      onboard.control.gains.climb_rate_q8 == 0) {
    fail("height_feedback", "is on but onboard.control.gains.height_q8 and climb_rate_q8 are both 0");
  }
  try {
    sim::validate(disturbances);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("OnboardFlightConfig.") + e.what());
  }
  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    if (disturbances[i].start_us < release_us) {
      fail("disturbances[" + std::to_string(i) + "].start_us", "must be >= release_us (the vehicle is held before)");
    }
  }
  if (!std::isfinite(ir_update_hz) || ir_update_hz < 0.0) fail("ir_update_hz", "must be finite and >= 0");
  if (navigation.enabled) {
    if (navigation.step_slots == 0) fail("navigation.step_slots", "must be >= 1");
    if (navigation.ir_push_slots == 0) fail("navigation.ir_push_slots", "must be >= 1");
    for (double sigma : navigation.initial_sigma) {  // p, v, theta
      if (!std::isfinite(sigma) || !(sigma > 0.0)) fail("navigation.initial_sigma", "must be finite and > 0");
    }
    if (!navigation.waypoints.empty()) {
      try {
        control::Trajectory t(navigation.waypoints, navigation.trajectory_mode);
      } catch (const std::invalid_argument& e) {
        fail("navigation.waypoints", e.what());
      }
    }
    // The vehicle's numbers are filled in by navigator_params(); the gains and limits are the user's.
    onboard::PositionControlParams c = navigation.control;
    c.hover_pwm = 0.5f * static_cast<float>(onboard.control.pwm_min + onboard.control.pwm_max);
    c.pwm_min = onboard.control.pwm_min;
    c.pwm_max = onboard.control.pwm_max;
    if (onboard::position_control_params_ok(c) == 0) {
      fail("navigation.control", "rejected by position_control_params_ok (gains >= 0 and finite, tilt limit in "
                                 "(0, 0.5] rad, climb limit in (0, g), lead >= 0)");
    }
  }
  const onboard::ParamStatus s = onboard::flight_params_check(onboard);
  if (s != onboard::ParamStatus::ok) {
    fail("onboard", std::string("rejected by flight_params_check: ") + param_status_name(s));
  }
}

double hover_rotor_speed_rad_s(const vehicle::VehicleParams& params) {
  const double omega_h = params.hover_rotor_speed_rad_s();
  if (params.fidelity == vehicle::ModelFidelity::kSimplified) return omega_h;  // (3-35)
  // Complete model: 4 T_BET(Omega) = m g at rest; T grows monotonically with Omega there.
  const double weight_N = params.mass_kg * params.gravity_m_s2;
  auto excess = [&](double w) {
    return 4.0 * vehicle::rotor_loads(params, w, Eigen::Vector3d::Zero()).thrust_N - weight_N;
  };
  double lo = 0.5 * omega_h;
  double hi = 2.0 * omega_h;
  if (excess(lo) > 0.0 || excess(hi) < 0.0) {
    throw std::invalid_argument("hover_rotor_speed_rad_s: no hover speed within [0.5, 2] Omega_H");
  }
  for (int i = 0; i < 200 && hi - lo > 1e-12 * omega_h; ++i) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

double hover_pwm(const OnboardFlightConfig& config) {
  const double v = vehicle::motor_voltage_for_rotor_speed(config.vehicle,
                                                          hover_rotor_speed_rad_s(config.vehicle));
  return v / config.battery_V * static_cast<double>(config.onboard.control.pwm_max);
}

std::uint16_t hover_throttle_ticks(const OnboardFlightConfig& config) {
  const onboard::ControllerParams& c = config.onboard.control;
  const double pwm = hover_pwm(config);
  const double target = std::nearbyint(pwm);
  if (!(target >= c.pwm_min && target <= c.pwm_max)) {
    throw std::invalid_argument("hover_throttle_ticks: hover needs PWM " + std::to_string(pwm) +
                                ", outside [pwm_min, pwm_max]");
  }
  // The smallest stick deflection whose rounded U_throttle (8-10) is that PWM.
  for (std::uint32_t rc = 0; rc <= c.rc_throttle_span_ticks; ++rc) {
    const std::int32_t u = onboard::controller_term<std::int32_t>(c.gains.rc_throttle_q8,
                                                                  static_cast<std::int16_t>(rc));
    if (u == static_cast<std::int32_t>(target)) {
      const std::uint32_t ticks = c.rc_throttle_min_ticks + rc;
      if (ticks > 65535u) break;
      return static_cast<std::uint16_t>(ticks);
    }
  }
  throw std::invalid_argument("hover_throttle_ticks: no throttle stick gives PWM " +
                              std::to_string(target) + " with P_RC_Throttle = " +
                              std::to_string(c.gains.rc_throttle_q8) + "/256");
}

std::array<double, 15> navigation_initial_sigma(const OnboardFlightConfig& config) {
  std::array<double, 15> s{};
  const OnboardSensorErrors& e = config.errors;
  const std::array<double, 3> gyro_scale = gyro_scales(config.scale);
  const double n = static_cast<double>(config.static_zero_samples);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto ki = static_cast<Eigen::Index>(k);
    s[onboard::kNavDp + k] = config.navigation.initial_sigma[0];
    s[onboard::kNavDv + k] = config.navigation.initial_sigma[1];
    s[onboard::kNavDtheta + k] = config.navigation.initial_sigma[2];
    const double q_a = config.scale.acc_m_s2_per_count;
    const double q_g = gyro_scale[k];
    if (n > 0.0) {
      s[onboard::kNavDba + k] = std::sqrt(e.acc_noise_sigma_m_s2(ki) * e.acc_noise_sigma_m_s2(ki) / n + q_a * q_a / 12.0);
      s[onboard::kNavDbg + k] = std::sqrt(e.gyro_noise_sigma_rad_s(ki) * e.gyro_noise_sigma_rad_s(ki) / n + q_g * q_g / 12.0);
    } else {  // the zero is the nominal null: the whole sensor bias is left, and a count
      s[onboard::kNavDba + k] = std::hypot(e.acc_bias_m_s2(ki), q_a);
      s[onboard::kNavDbg + k] = std::hypot(e.gyro_bias_rad_s(ki), q_g);
    }
  }
  return s;
}

OnboardFlightConfig onboard_flight_config(const sim::Scenario& scenario) {
  OnboardFlightConfig c;
  c.seed = scenario.seed;
  c.vehicle = scenario.vehicle;
  c.room = scenario.room;
  c.initial.position_ned_m = scenario.initial.position_ned_m;
  c.initial.velocity_body_m_s = scenario.initial.velocity_body_m_s;
  c.initial.euler_rad = scenario.initial.euler_rad;
  c.initial.rate_body_rad_s = scenario.initial.rate_body_rad_s;
  c.duration_us = c.release_us + math::to_microseconds(scenario.duration_s);
  for (sim::Disturbance d : scenario.disturbances) {
    d.start_us += c.release_us;
    c.disturbances.push_back(d);
  }
  double ir_hz = 0.0;
  c.navigation.ir_present = 0;
  for (std::size_t s = 0; s < scenario.sensors.ir.size(); ++s) {
    const sensors::IrConfig& ir = scenario.sensors.ir[s];
    if (!ir.enabled) continue;
    ir_hz = std::max(ir_hz, ir.channel.rate_hz);
    c.navigation.ir_present = static_cast<std::uint8_t>(c.navigation.ir_present | (1u << s));
  }
  c.ir_enabled = ir_hz > 0.0;
  c.ir_update_hz = ir_hz;
  c.navigation.enabled = true;
  c.navigation.trajectory_mode = scenario.trajectory_mode;
  for (control::Waypoint w : scenario.waypoints) {
    w.t_s += math::to_seconds(c.release_us);
    c.navigation.waypoints.push_back(w);
  }
  return c;
}

onboard::NavigatorParams navigator_params(const OnboardFlightConfig& config, const std::array<std::uint16_t, 6>& zero) {
  onboard::NavigatorParams p;
  onboard::NavParams& n = p.nav;
  const double slot_s = static_cast<double>(onboard::kAdcCycleLength) *  // Table 8-1: 24 conversions
                        static_cast<double>(config.timing.adc_conversion_us_num) /
                        static_cast<double>(config.timing.adc_conversion_us_den) * 1e-6;
  n.gravity_m_s2 = static_cast<float>(config.vehicle.gravity_m_s2);
  n.room_m[0] = static_cast<float>(config.room.x_room_m);
  n.room_m[1] = static_cast<float>(config.room.y_room_m);
  n.room_m[2] = static_cast<float>(config.room.z_room_m);
  const Eigen::Vector3d m =
      math::magnetic_reference_ned(config.room, config.mag.inclination_rad, config.mag.declination_rad).normalized();
  const std::array<double, 3> gyro_scale = gyro_scales(config.scale);
  const OnboardSensorErrors& e = config.errors;
  for (int k = 0; k < 3; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    n.mag_ned[k] = static_cast<float>(m(k));
    n.gyro_rad_s_per_count[k] = static_cast<float>(gyro_scale[ku]);
    // Noise densities of the slot's readings (one a slot, each with the sensor's white noise and
    // the count's rounding, variance q^2 / 12) times the slot period: the noise of a summed
    // increment. The bias walks are the flight's own (rate densities), with a floor for what the
    // model leaves out (the rounding of the static zero, 0.5 count, settles in the bias states).
    const double q_g = gyro_scale[ku];
    const double q_a = config.scale.acc_m_s2_per_count;
    n.gyro_noise_psd[k] = static_cast<float>((e.gyro_noise_sigma_rad_s(k) * e.gyro_noise_sigma_rad_s(k) + q_g * q_g / 12.0) * slot_s);
    n.acc_noise_psd[k] = static_cast<float>((e.acc_noise_sigma_m_s2(k) * e.acc_noise_sigma_m_s2(k) + q_a * q_a / 12.0) * slot_s);
    n.gyro_bias_walk_psd[k] = static_cast<float>(std::max(e.gyro_bias_walk_rad_s_sqrt_s(k) * e.gyro_bias_walk_rad_s_sqrt_s(k), 1e-7));
    n.acc_bias_walk_psd[k] = static_cast<float>(std::max(e.acc_bias_walk_m_s2_sqrt_s(k) * e.acc_bias_walk_m_s2_sqrt_s(k), 1e-5));
    const double counts_rounding = 1.0 / (config.mag.magnitude_counts * std::sqrt(12.0));  // of the unit field
    n.mag_var[k] = static_cast<float>(e.mag_noise_sigma(k) * e.mag_noise_sigma(k) + counts_rounding * counts_rounding);
  }
  n.acc_m_s2_per_count = static_cast<float>(config.scale.acc_m_s2_per_count);
  n.slot_dt_s = static_cast<float>(slot_s);
  for (int s = 0; s < math::kIrSensorCount; ++s) {
    const auto su = static_cast<std::size_t>(s);
    n.ir_offset_m[s] = static_cast<float>(math::ir_default_offset_body_m(static_cast<math::IrSensor>(s)).norm());
    n.ir_var_m2[s] = static_cast<float>(e.ir_noise_sigma_m * e.ir_noise_sigma_m);
    n.ir_curve_a[s] = static_cast<float>(config.ir_curves[su].a_count_m);
    n.ir_curve_b[s] = static_cast<float>(config.ir_curves[su].b_m);
  }
  // NavParams has one plausibility range for all six: the tightest of the fitted parts.
  n.ir_min_m = 0.0f;
  n.ir_max_m = 1e30f;
  for (const IrAdcCurve& c : config.ir_curves) {
    n.ir_min_m = std::max(n.ir_min_m, static_cast<float>(c.min_range_m));
    n.ir_max_m = std::min(n.ir_max_m, static_cast<float>(c.max_range_m));
  }
  // The robust profile's gates (chi2inv(0.999, 3), chi2inv(0.999, 1)): a wild reading is refused.
  n.mag_gate_nis = 16.27f;
  n.ir_gate_nis = 10.83f;

  const OnboardNavigationConfig& nav = config.navigation;
  p.control = nav.control;
  p.control.gravity_m_s2 = n.gravity_m_s2;
  p.control.hover_pwm = static_cast<float>(hover_pwm(config));
  p.control.pwm_min = config.onboard.control.pwm_min;
  p.control.pwm_max = config.onboard.control.pwm_max;
  p.control.roll_units_per_rad = static_cast<float>(1.0 / host::roll_unit_rad(config.scale));
  p.control.pitch_units_per_rad = static_cast<float>(1.0 / host::pitch_unit_rad(config.scale));
  p.control.roll_setpoint_limit = config.onboard.control.roll_setpoint_limit;
  p.control.pitch_setpoint_limit = config.onboard.control.pitch_setpoint_limit;
  p.step_slots = nav.step_slots;
  // The command acts from the next handover to the one after: predict to the middle of that.
  p.control.lead_s = static_cast<float>(1.5 * nav.step_slots * slot_s);
  p.ir_push_slots = nav.ir_push_slots;
  p.ir_present = config.ir_enabled ? nav.ir_present : std::uint8_t{0};
  for (std::size_t i = 0; i < 6; ++i) p.zero[i] = zero[i];
  return p;
}

OnboardFlight::OnboardFlight(const OnboardFlightConfig& config)
    : config_((config.validate(), config)),
      model_(config_.vehicle),
      loop_(config.onboard, config.timing, 0),
      gyro_gen_(sensors::make_generator(config.seed, kGyroStream)),
      acc_gen_(sensors::make_generator(config.seed, kAccStream)),
      mag_gen_(sensors::make_generator(config.seed, kMagStream)),
      ir_gen_(sensors::make_generator(config.seed, kIrStream)),
      gyro_axes_(imu_axes(config_.errors.gyro_bias_rad_s, config_.errors.gyro_noise_sigma_rad_s,
                          config_.errors.gyro_bias_walk_rad_s_sqrt_s)),
      acc_axes_(imu_axes(config_.errors.acc_bias_m_s2, config_.errors.acc_noise_sigma_m_s2,
                         config_.errors.acc_bias_walk_m_s2_sqrt_s)) {
  throttle_ticks_ = hover_throttle_ticks(config_);
  mag_ned_counts_ = config_.mag.magnitude_counts *
                    math::magnetic_reference_ned(config_.room, config_.mag.inclination_rad,
                                                 config_.mag.declination_rad);
  height_setpoint_z_m_ = std::isnan(config_.height_setpoint_z_ned_m) ? config_.initial.position_ned_m.z()
                                                                     : config_.height_setpoint_z_ned_m;

  const double omega = hover_rotor_speed_rad_s(config_.vehicle);
  x_seg_.position_ned_m = config_.initial.position_ned_m;
  x_seg_.velocity_body_m_s = config_.initial.velocity_body_m_s;
  x_seg_.q_ned_body = math::quat_from_euler(config_.initial.euler_rad);
  x_seg_.rate_body_rad_s = config_.initial.rate_body_rad_s;
  x_seg_.rotor_speed_rad_s.setConstant(omega);
  // Until the first slot sets the PWM the motors hold the hover voltage.
  voltage_V_.setConstant(vehicle::clamp_motor_voltage(
      config_.vehicle, vehicle::motor_voltage_for_rotor_speed(config_.vehicle, omega)));

  std::array<std::uint16_t, 6> nav_zero{};
  if (config_.static_zero_samples > 0) {
    onboard::FlightParams params = config_.onboard;
    params.zero = measure_static_zero(&nav_zero);
    loop_ = onboard::MainLoopModel(params, config_.timing, 0);
  } else {
    const onboard::SensorZero& z = config_.onboard.zero;
    // The z accelerometer's zero from its nominal null: level, it reads -g (5-4).
    nav_zero = {z.gyro_x, z.gyro_y, z.gyro_z, z.acc_x, z.acc_y,
                adc_clip_u16(config_.acc_null_counts[2])};
  }
  if (config_.navigation.enabled) start_navigation(nav_zero);
  const double psi_bam = config_.yaw_setpoint_rad / host::kPi * 32768.0;
  loop_.set_yaw_setpoint_bam(onboard::wrap16(static_cast<std::int32_t>(
      std::llround(std::remainder(psi_bam, 65536.0)))));
  if (config_.height_feedback) update_outer_loop(0);
}

onboard::SensorZero OnboardFlight::measure_static_zero(std::array<std::uint16_t, 6>* nav_zero) {
  // Section 8-2's static measurement, before t = 0: the vehicle held still at its initial
  // attitude (zero rate, specific force -R^T g), every reading drawn from the sensors' own
  // generators (and biases) in a fixed order. The rounded mean is the zero. With the navigation
  // task the z accelerometer is read too (after the others, so that the thesis's five draw as
  // before), its zero the mean minus the counts of the level specific force -g cos(phi) cos(theta).
  constexpr Input kChannels[6] = {Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::acc_x, Input::acc_y, Input::acc_z};
  const std::size_t channels = config_.navigation.enabled ? 6 : 5;
  std::array<double, 6> sum{};
  const vehicle::VehicleState saved = x_seg_;
  x_seg_.rate_body_rad_s.setZero();
  x_seg_.velocity_body_m_s.setZero();
  calibrating_ = true;
  for (std::uint32_t n = 0; n < config_.static_zero_samples; ++n) {
    for (std::size_t c = 0; c < channels; ++c) sum[c] += static_cast<double>(sample(kChannels[c], 0));
  }
  x_seg_ = saved;
  calibrating_ = false;
  clips_ = AdcClipCounts{};
  const double n = static_cast<double>(config_.static_zero_samples);
  onboard::SensorZero z;
  z.gyro_x = adc_clip_u16(sum[0] / n);
  z.gyro_y = adc_clip_u16(sum[1] / n);
  z.gyro_z = adc_clip_u16(sum[2] / n);
  z.acc_x = adc_clip_u16(sum[3] / n);
  z.acc_y = adc_clip_u16(sum[4] / n);
  if (nav_zero != nullptr) {
    const Eigen::Matrix3d R = x_seg_.q_ned_body.toRotationMatrix();  // the initial attitude (restored above)
    const double f_z = -config_.vehicle.gravity_m_s2 * R(2, 2);
    *nav_zero = {z.gyro_x, z.gyro_y, z.gyro_z, z.acc_x, z.acc_y,
                 channels == 6 ? adc_clip_u16(sum[5] / n - f_z / config_.scale.acc_m_s2_per_count)
                               : adc_clip_u16(config_.acc_null_counts[2])};
  }
  return z;
}

std::uint64_t OnboardFlight::next_boundary_after(std::uint64_t time_us) const {
  const std::uint64_t period = config_.physics_period_us;
  std::uint64_t next = (time_us / period + 1) * period;
  if (config_.release_us > time_us) next = std::min(next, config_.release_us);
  for (const sim::Disturbance& d : config_.disturbances) {
    if (d.start_us > time_us) next = std::min(next, d.start_us);
    if (d.end_us() > time_us) next = std::min(next, d.end_us());
  }
  return next;
}

void OnboardFlight::commit_boundaries_up_to(std::uint64_t time_us) {
  for (std::uint64_t next = next_boundary_after(t_seg_us_); next <= time_us;
       next = next_boundary_after(t_seg_us_)) {
    if (t_seg_us_ >= config_.release_us) {
      x_seg_ = model_.step_rk4(x_seg_, voltage_V_,
                                 math::to_seconds(next - t_seg_us_), sim::wrench_at(config_.disturbances, t_seg_us_));
    }
    t_seg_us_ = next;
    t_sample_us_ = kNever;
    if (next % config_.physics_period_us == 0 && observers_ != nullptr && observers_->physics) {
      observers_->physics(next, x_seg_);
    }
  }
}

const vehicle::VehicleState& OnboardFlight::state_at(std::uint64_t time_us) {
  // Callers have committed every boundary <= time_us, so the inputs are constant on
  // [t_seg, time_us]; while held (t_seg < release) the state does not move.
  if (time_us == t_seg_us_ || t_seg_us_ < config_.release_us) return x_seg_;
  if (time_us != t_sample_us_) {
    x_sample_ = model_.step_rk4(x_seg_, voltage_V_,
                                  math::to_seconds(time_us - t_seg_us_),
                                  sim::wrench_at(config_.disturbances, t_seg_us_));
    t_sample_us_ = time_us;
  }
  return x_sample_;
}

void OnboardFlight::set_voltages(std::uint64_t time_us, const Eigen::Vector4d& voltage_V) {
  commit_boundaries_up_to(time_us);
  if (time_us > t_seg_us_) {
    x_seg_ = state_at(time_us);  // the input changes here: a boundary
    t_seg_us_ = time_us;
  }
  voltage_V_ = voltage_V;
  t_sample_us_ = kNever;
}

onboard::RcCommand OnboardFlight::rc_at(std::uint64_t time_us) const {
  onboard::RcCommand rc = config_.rc_schedule ? config_.rc_schedule(time_us) : config_.rc;
  if (rc.throttle_ticks == 0) rc.throttle_ticks = throttle_ticks_;
  return rc;
}

std::int32_t OnboardFlight::sample(Input input, std::uint64_t time_us) {
  commit_boundaries_up_to(time_us);
  const OnboardSensorErrors& err = config_.errors;
  switch (input) {
    case Input::gyro_x:
    case Input::gyro_y:
    case Input::gyro_z: {
      const int k = static_cast<int>(input) - static_cast<int>(Input::gyro_x);
      const auto ku = static_cast<std::size_t>(k);
      const double scale = k == 0 ? config_.scale.gyro_x_rad_s_per_count
                                  : (k == 1 ? config_.scale.gyro_y_rad_s_per_count
                                            : config_.scale.gyro_z_rad_s_per_count);
      // (5-2): rate + bias + noise, then App. C counts, 10-bit clip.
      const double measured =
          read_axis(gyro_axes_[ku], gyro_walk_us_[ku], state_at(time_us).rate_body_rad_s(k), time_us, gyro_gen_);
      const std::uint16_t c = host::si_to_adc_counts(measured, scale, config_.gyro_null_counts[ku]);
      if (on_rail(c)) ++clips_.gyro;
      return c;
    }
    case Input::acc_x:
    case Input::acc_y:
    case Input::acc_z: {
      const int k = static_cast<int>(input) - static_cast<int>(Input::acc_x);
      const auto ku = static_cast<std::size_t>(k);
      const vehicle::VehicleState& x = state_at(time_us);
      Eigen::Vector3d v_dot = Eigen::Vector3d::Zero();  // held still before release
      if (time_us >= config_.release_us && !calibrating_) {
        v_dot = model_.derivative(x, voltage_V_, sim::wrench_at(config_.disturbances, time_us)).velocity_dot_body_m_s2;
      }
      // (5-4) specific force, (5-5) + bias + noise.
      const Eigen::Matrix3d R_ned_body = x.q_ned_body.normalized().toRotationMatrix();
      const Eigen::Vector3d f =
          math::specific_force_body(v_dot, x.rate_body_rad_s, x.velocity_body_m_s,
                                    math::gravity_body(R_ned_body, config_.vehicle.gravity_m_s2));
      const double measured = read_axis(acc_axes_[ku], acc_walk_us_[ku], f(k), time_us, acc_gen_);
      const std::uint16_t c =
          host::si_to_adc_counts(measured, config_.scale.acc_m_s2_per_count, config_.acc_null_counts[ku]);
      if (on_rail(c)) ++clips_.acc;
      return c;
    }
    case Input::battery:
      return adc_clip_u16(config_.battery_V / config_.battery_volts_per_count);
    case Input::channel_1:
    case Input::channel_2:
    case Input::channel_3:
    case Input::channel_4:
    case Input::channel_5:
    case Input::channel_6: {
      if (!config_.ir_enabled) return 0;
      const int k = static_cast<int>(input) - static_cast<int>(Input::channel_1);
      const double range_m = ir_reading_m(k, time_us);
      if (!std::isfinite(range_m)) return 0;  // mounting point outside the room: no reflection
      // (5-11) then the inverse of (9-1): counts = a / (d - b).
      const IrAdcCurve& curve = config_.ir_curves[static_cast<std::size_t>(k)];
      const double d = range_m - curve.b_m;
      const std::uint16_t c = d > 0.0 ? adc_clip_u16(curve.a_count_m / d) : std::uint16_t{1023};
      if (on_rail(c)) ++clips_.ir;
      return c;
    }
    case Input::channel_7:
    case Input::channel_8:
      return 0;  // free connectors
    case Input::mag_x:
    case Input::mag_y:
    case Input::mag_z: {
      const int k = static_cast<int>(input) - static_cast<int>(Input::mag_x);
      const vehicle::VehicleState& x = state_at(time_us);
      // (5-6), (5-8): body components of the field plus noise, 16-bit counts.
      const Eigen::Vector3d m_body = x.q_ned_body.normalized().conjugate() * mag_ned_counts_;
      const double noise = err.mag_noise_sigma(k) * config_.mag.magnitude_counts *
                           math::standard_normal(mag_gen_);
      return sat16_from_double(m_body(k) + noise);
    }
    case Input::rc_throttle: return rc_at(time_us).throttle_ticks;
    case Input::rc_roll: return rc_at(time_us).roll_ticks;
    case Input::rc_pitch: return rc_at(time_us).pitch_ticks;
    case Input::rc_yaw: return rc_at(time_us).yaw_ticks;
  }
  return 0;
}

double OnboardFlight::ir_reading_m(int k, std::uint64_t time_us) {
  const auto ku = static_cast<std::size_t>(k);
  if (config_.ir_update_hz > 0.0 && time_us < ir_next_us_[ku]) return ir_held_m_[ku];
  const auto sensor = static_cast<math::IrSensor>(k);
  const vehicle::VehicleState& x = state_at(time_us);
  const Eigen::Matrix3d R = x.q_ned_body.normalized().toRotationMatrix();
  const auto hit = sensors::ir_true_hit(config_.room, sensor, math::ir_default_offset_body_m(sensor),
                                        x.position_ned_m, R);
  const double noise = config_.errors.ir_noise_sigma_m * math::standard_normal(ir_gen_);
  const double range_m = hit ? hit->distance_m + noise : std::numeric_limits<double>::quiet_NaN();
  if (config_.ir_update_hz > 0.0) {
    // The next update of the sensor's own clock (all six start at power-on).
    const double period_us = math::kMicrosecondsPerSecond / config_.ir_update_hz;
    const auto n = static_cast<std::uint64_t>(std::floor(static_cast<double>(time_us) / period_us)) + 1;
    ir_next_us_[ku] = static_cast<std::uint64_t>(std::ceil(static_cast<double>(n) * period_us));
    ir_held_m_[ku] = range_m;
  }
  return range_m;
}

void OnboardFlight::start_navigation(const std::array<std::uint16_t, 6>& zero) {
  nav_params_ = hil::navigator_params(config_, zero);
  const OnboardNavigationConfig& nav = config_.navigation;
  if (!nav.waypoints.empty()) trajectory_.emplace(nav.waypoints, nav.trajectory_mode);
  onboard::NavNominal x0;
  const Eigen::Quaterniond q0 = x_seg_.q_ned_body;  // the initial attitude: the constructor's, not yet flown
  const Eigen::Vector3d v0 = q0 * config_.initial.velocity_body_m_s;
  for (int k = 0; k < 3; ++k) {
    x0.p[k] = static_cast<float>(config_.initial.position_ned_m(k));
    x0.v[k] = static_cast<float>(v0(k));
  }
  x0.q[0] = static_cast<float>(q0.w());
  x0.q[1] = static_cast<float>(q0.x());
  x0.q[2] = static_cast<float>(q0.y());
  x0.q[3] = static_cast<float>(q0.z());
  const std::array<double, 15> s0 = navigation_initial_sigma(config_);
  float sigma[onboard::kNavStates];
  for (std::size_t i = 0; i < s0.size(); ++i) sigma[i] = static_cast<float>(s0[i]);
  float P0[onboard::kNavPSize];
  onboard::nav_diagonal_covariance(sigma, P0);
  navigator_ = std::make_unique<onboard::Navigator>();
  onboard::navigator_init(*navigator_, x0, P0);
  loop_.attach_navigator(&nav_params_, navigator_.get());
  nav_period_us_ = math::to_microseconds(static_cast<double>(nav.step_slots) * static_cast<double>(nav_params_.nav.slot_dt_s));
  set_nav_reference(nav_period_us_);  // the first handover
}

void OnboardFlight::set_nav_reference(std::uint64_t handover_us) {
  // The uplink: where to be at the time the step at handover_us aims its command at.
  onboard::PositionReference& ref = navigator_->reference;
  const double t_s = math::to_seconds(handover_us) + static_cast<double>(nav_params_.control.lead_s);
  const control::Reference r = trajectory_ ? trajectory_->sample(t_s)
                                           : control::hold_reference(config_.initial.position_ned_m, 0.0);
  for (int k = 0; k < 3; ++k) {
    ref.p[k] = static_cast<float>(r.position_ned_m(k));
    ref.v[k] = static_cast<float>(r.velocity_ned_m_s(k));
    ref.a[k] = static_cast<float>(r.acceleration_ned_m_s2(k));
  }
  ref.valid = true;
}

void OnboardFlight::update_outer_loop(std::uint64_t time_us) {
  const vehicle::VehicleState& x = state_at(time_us);
  onboard::OuterLoopInput outer;
  outer.height_valid = true;
  outer.z_mm = sat16_from_double(x.position_ned_m.z() * 1000.0);
  outer.z_setpoint_mm = sat16_from_double(height_setpoint_z_m_ * 1000.0);
  outer.z_rate_mm_s = sat16_from_double((x.q_ned_body * x.velocity_body_m_s).z() * 1000.0);  // (3-4)
  loop_.set_outer_loop(outer);
}

void OnboardFlight::run_until(std::uint64_t end_time_us, const OnboardObservers& observers) {
  observers_ = &observers;
  if (!started_) {
    started_ = true;
    if (observers.physics) observers.physics(0, x_seg_);
  }
  for (onboard::Request r = loop_.next_request(); r.time_us <= end_time_us; r = loop_.next_request()) {
    if (!loop_.provide(sample(r.input, r.time_us))) continue;
    const onboard::LoopEvent& ev = loop_.last_event();
    if (ev.slot_ran) {
      Eigen::Vector4d v;
      for (int i = 0; i < 4; ++i) {
        v(i) = vehicle::clamp_motor_voltage(
            config_.vehicle, host::pwm_to_voltage(ev.motor_pwm[i], config_.onboard.control.pwm_max,
                                                  config_.battery_V));
      }
      set_voltages(ev.time_us, v);
      ++slots_;
      if (observers.slot) {
        OnboardSlotRecord rec;
        rec.time_us = ev.time_us;
        rec.loop_index = ev.loop_index;
        rec.truth = state_at(ev.time_us);
        rec.truth_euler_rad = vehicle::euler_rad(rec.truth);
        rec.filter_euler_rad << filter_angles_rad(), host::bam_to_rad(loop_.last_slot().estimate.yaw_bam);
        rec.filter_bias_rad_s = filter_bias_rad_s();
        rec.gyro_bias_rad_s << gyro_axes_[0].bias(), gyro_axes_[1].bias(), gyro_axes_[2].bias();
        rec.input = loop_.last_slot_input();
        rec.output = loop_.last_slot();
        rec.motor_voltage_V = voltage_V_;
        observers.slot(rec);
      }
    }
    if (ev.nav_stepped) {
      if (observers.nav) {
        OnboardNavRecord rec;
        rec.time_us = ev.time_us;
        rec.truth = state_at(ev.time_us);
        rec.estimate = navigator_->state;
        rec.reference = navigator_->reference;
        rec.command = navigator_->next;
        const std::array<double, 3> gyro_scale = gyro_scales(config_.scale);
        for (std::size_t k = 0; k < 3; ++k) {
          const auto ki = static_cast<Eigen::Index>(k);
          rec.true_gyro_bias_rad_s(ki) =
              gyro_axes_[k].bias() +
              (static_cast<double>(config_.gyro_null_counts[k]) - static_cast<double>(nav_params_.zero[k])) * gyro_scale[k];
          rec.true_acc_bias_m_s2(ki) =
              acc_axes_[k].bias() + (static_cast<double>(config_.acc_null_counts[k]) - static_cast<double>(nav_params_.zero[3 + k])) *
                                        config_.scale.acc_m_s2_per_count;
        }
        observers.nav(rec);
      }
      set_nav_reference(ev.time_us + nav_period_us_);
    }
    if (config_.height_feedback) update_outer_loop(ev.time_us);
    if (observers.loop) observers.loop(ev);
  }
  commit_boundaries_up_to(end_time_us);
  now_us_ = std::max(now_us_, end_time_us);
  observers_ = nullptr;
}

void OnboardFlight::run(const OnboardObservers& observers) { run_until(config_.duration_us, observers); }

vehicle::VehicleState OnboardFlight::truth() const {
  // The state at now_us_ without committing it (a const copy of state_at).
  if (now_us_ == t_seg_us_ || t_seg_us_ < config_.release_us) return x_seg_;
  return model_.step_rk4(x_seg_, voltage_V_,
                           math::to_seconds(now_us_ - t_seg_us_), sim::wrench_at(config_.disturbances, t_seg_us_));
}

Eigen::Vector2d OnboardFlight::filter_angles_rad() const {
  const onboard::FlightState& s = loop_.filter_state();
  return {static_cast<double>(s.roll.angle_q8) / 256.0 * host::roll_unit_rad(config_.scale),
          static_cast<double>(s.pitch.angle_q8) / 256.0 * host::pitch_unit_rad(config_.scale)};
}

Eigen::Vector2d OnboardFlight::filter_bias_rad_s() const {
  const onboard::FlightState& s = loop_.filter_state();
  constexpr double kQ24 = 16777216.0;
  return {static_cast<double>(s.roll.bias_q24) / kQ24 * config_.scale.gyro_x_rad_s_per_count,
          static_cast<double>(s.pitch.bias_q24) / kQ24 * config_.scale.gyro_y_rad_s_per_count};
}

}  // namespace quadnav::hil
