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

  if (config_.static_zero_samples > 0) {
    onboard::FlightParams params = config_.onboard;
    params.zero = measure_static_zero();
    loop_ = onboard::MainLoopModel(params, config_.timing, 0);
  }
  const double psi_bam = config_.yaw_setpoint_rad / host::kPi * 32768.0;
  loop_.set_yaw_setpoint_bam(onboard::wrap16(static_cast<std::int32_t>(
      std::llround(std::remainder(psi_bam, 65536.0)))));
  if (config_.height_feedback) update_outer_loop(0);
}

onboard::SensorZero OnboardFlight::measure_static_zero() {
  // Section 8-2's static measurement, before t = 0: the vehicle held still at its initial
  // attitude (zero rate, specific force -R^T g), every reading drawn from the sensors' own
  // generators (and biases) in a fixed order. The rounded mean is the zero.
  constexpr Input kChannels[5] = {Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::acc_x, Input::acc_y};
  std::array<double, 5> sum{};
  const vehicle::VehicleState saved = x_seg_;
  x_seg_.rate_body_rad_s.setZero();
  x_seg_.velocity_body_m_s.setZero();
  calibrating_ = true;
  for (std::uint32_t n = 0; n < config_.static_zero_samples; ++n) {
    for (std::size_t c = 0; c < 5; ++c) sum[c] += static_cast<double>(sample(kChannels[c], 0));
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
      const auto sensor = static_cast<math::IrSensor>(k);
      const vehicle::VehicleState& x = state_at(time_us);
      const Eigen::Matrix3d R = x.q_ned_body.normalized().toRotationMatrix();
      const auto hit = sensors::ir_true_hit(config_.room, sensor, math::ir_default_offset_body_m(sensor),
                                            x.position_ned_m, R);
      const double noise = config_.errors.ir_noise_sigma_m * math::standard_normal(ir_gen_);
      if (!hit) return 0;  // mounting point outside the room: no reflection
      // (5-11) then the inverse of (9-1): counts = a / (d - b).
      const IrAdcCurve& curve = config_.ir_curves[static_cast<std::size_t>(k)];
      const double d = hit->distance_m + noise - curve.b_m;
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
