#include "quadnav/sim/simulator.hpp"

#include <cmath>
#include <stdexcept>

#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/vehicle/motor.hpp"
#include "quadnav/vehicle/rotor.hpp"

namespace quadnav::sim {

control::ControllerParams controller_params_for(const Scenario& s) {
  // Flown on the estimate: the loops designed for it (docs/control.md, "Flying on the estimate").
  const bool estimate_loops = s.fly_on == FlyOn::kEstimate && s.controller_on_estimate.enabled;
  control::ControllerParams c = estimate_loops ? control::with_loops(s.controller, s.controller_on_estimate.loops) : s.controller;
  // The controller knows the vehicle only through these numbers (docs/architecture.md).
  c.mass_kg = s.vehicle.mass_kg;
  c.gravity_m_s2 = s.vehicle.gravity_m_s2;
  c.mixer.thrust_factor_N_s2 = s.vehicle.thrust_factor_N_s2;
  c.mixer.drag_factor_N_m_s2 = s.vehicle.drag_factor_N_m_s2;
  if (s.controller_uses_model_hover_factors && s.vehicle.fidelity == vehicle::ModelFidelity::kComplete) {
    // b and d as a hover test of this model would measure them: (3-35), (3-36) at Omega_H.
    const double w = s.vehicle.hover_rotor_speed_rad_s();
    const vehicle::RotorLoads hover = vehicle::rotor_loads(s.vehicle, w, Eigen::Vector3d::Zero());
    c.mixer.thrust_factor_N_s2 = hover.thrust_N / (w * w);
    c.mixer.drag_factor_N_m_s2 = hover.drag_torque_N_m / (w * w);
  }
  // Never command more than the motors can hold at u_max.
  c.mixer.rotor_speed_max_rad_s = std::min(c.mixer.rotor_speed_max_rad_s, vehicle::max_rotor_speed_rad_s(s.vehicle));
  return c;
}

namespace {

// The waypoints delayed by a hold (the trajectory holds the first one before it).
std::vector<control::Waypoint> delayed(std::vector<control::Waypoint> waypoints, std::uint64_t hold_us) {
  if (hold_us == 0) return waypoints;
  const double hold_s = math::to_seconds(hold_us);
  for (auto& w : waypoints) w.t_s += hold_s;
  return waypoints;
}

vehicle::VehicleState initial_truth(const Scenario& s) {
  vehicle::VehicleState x;
  x.position_ned_m = s.initial.position_ned_m;
  x.velocity_body_m_s = s.initial.velocity_body_m_s;
  x.q_ned_body = math::quat_from_euler(s.initial.euler_rad);
  x.rate_body_rad_s = s.initial.rate_body_rad_s;
  const double hover = s.vehicle.hover_rotor_speed_rad_s();
  for (int i = 0; i < 4; ++i) {
    const double w = s.initial.rotor_speed_rad_s(i);
    x.rotor_speed_rad_s(i) = std::isnan(w) ? hover : w;
  }
  return x;
}

}  // namespace

control::NavState nav_state_from_truth(const vehicle::VehicleState& truth) {
  control::NavState n;
  n.position_ned_m = truth.position_ned_m;
  n.velocity_ned_m_s = truth.q_ned_body * truth.velocity_body_m_s;  // (3-4)
  n.euler_rad = vehicle::euler_rad(truth);
  n.rate_body_rad_s = truth.rate_body_rad_s;
  return n;
}

Simulator::Simulator(const Scenario& scenario, std::unique_ptr<StateSource> source)
    : scenario_(scenario),
      trajectory_((validate(scenario), delayed(scenario.waypoints, source ? source->hold_us() : 0)),
                  scenario.trajectory_mode),
      model_(scenario.vehicle),
      controller_(controller_params_for(scenario)),
      sensors_(scenario.sensors, scenario.seed),
      faults_(scenario.faults, scenario.seed),
      source_(source ? std::move(source) : std::make_unique<TruthSource>()) {
  hold_us_ = source_->hold_us();
  truth_ = initial_truth(scenario_);
  const double w_max = vehicle::max_rotor_speed_rad_s(scenario_.vehicle);
  max_thrust_N_ = 4.0 * scenario_.vehicle.thrust_factor_N_s2 * w_max * w_max;
  throttle_ = scenario_.vehicle.mass_kg * scenario_.vehicle.gravity_m_s2 / max_thrust_N_;  // hover
  for (int i = 0; i < 4; ++i) {
    voltage_V_(i) = vehicle::clamp_motor_voltage(
        scenario_.vehicle, vehicle::motor_voltage_for_rotor_speed(scenario_.vehicle, truth_.rotor_speed_rad_s(i)));
  }
  end_time_us_ = math::to_microseconds(scenario_.duration_s) + hold_us_;
  // The first controller tick is the first one at or after the release.
  while (hold_us_ > 0 && tick_time_us(scenario_.rates.controller_hz, controller_tick_index_) < hold_us_) {
    ++controller_tick_index_;
  }
  next_controller_us_ = tick_time_us(scenario_.rates.controller_hz, controller_tick_index_);
  next_sensor_us_ = sensors_.next_sample_time_us();
  // A rate that divides 1e6: k 1e6 / f is then the exact integer k P, and so is its floor.
  const double rate = scenario_.rates.physics_hz;
  if (rate >= 1.0 && rate <= 1e6 && rate == std::floor(rate) && std::fmod(1e6, rate) == 0.0) {
    physics_period_us_ = static_cast<std::uint64_t>(1e6 / rate);
  }
}

std::uint64_t Simulator::physics_time_us(std::uint64_t k) const {
  // k 1e6 is exact below 2^53 (about 285 years of simulated time at any rate).
  constexpr std::uint64_t kExactTicks = (std::uint64_t{1} << 53) / 1000000u;
  if (physics_period_us_ != 0 && k < kExactTicks) return k * physics_period_us_;
  return tick_time_us(scenario_.rates.physics_hz, k);
}

vehicle::ExternalWrench Simulator::disturbance_at(std::uint64_t time_us) const {
  if (time_us < hold_us_) return {};
  return wrench_at(scenario_.disturbances, time_us - hold_us_);  // scenario times count from the release
}

Eigen::Vector3d Simulator::specific_force_body_m_s2() const {
  const auto d = model_.derivative(truth_, voltage_V_, disturbance_at(time_us_));
  return math::specific_force_body(d.velocity_dot_body_m_s2, truth_.rate_body_rad_s, truth_.velocity_body_m_s,
                                   math::gravity_body(truth_.q_ned_body, scenario_.vehicle.gravity_m_s2));  // (5-4)
}

void Simulator::step(const SimObservers& observers) {
  // Sensors due now see the state at this instant.
  if (time_us_ >= next_sensor_us_) {
    sensors::SensorTruth st;
    st.position_ned_m = truth_.position_ned_m;
    st.velocity_body_m_s = truth_.velocity_body_m_s;
    st.q_ned_body = truth_.q_ned_body;
    st.rate_body_rad_s = truth_.rate_body_rad_s;
    // Held still: the hand carries the weight, the accelerometer reads -R^T g (5-4 with V_dot = 0).
    st.specific_force_body_m_s2 =
        time_us_ < hold_us_
            ? math::specific_force_at_rest(truth_.q_ned_body, scenario_.vehicle.gravity_m_s2)
            : specific_force_body_m_s2();
    sensors_.sample(time_us_, st, sample_);
    sample_empty_ = false;
    next_sensor_us_ = sensors_.next_sample_time_us();
    // Fault times count from the release, as the disturbances'.
    const double t_fault_s = time_us_ < hold_us_ ? -1.0 : math::to_seconds(time_us_ - hold_us_);
    if (faults_.any()) faults_.apply(t_fault_s, throttle_, scenario_.sensors.mag.normalise, sample_);
    const bool any = sample_.measured.any();
    const std::uint64_t log_us = any ? faults_.log_time_us(t_fault_s, time_us_) : time_us_;
    if (observers.sensors && any) {
      if (log_us == time_us_) {
        observers.sensors(sample_);
      } else {  // a time jump: only the logged stamp moves
        sensors::SimulatedSample shifted = sample_;
        shifted.measured.time_us = log_us;
        observers.sensors(shifted);
      }
    }
  } else {
    if (!sample_empty_) {  // clearing the whole sample at every physics step is costly
      sample_ = sensors::SimulatedSample{};
      sample_empty_ = true;
    }
    sample_.measured.time_us = time_us_;
    sample_.truth.gyro_bias_rad_s = sensors_.gyro_bias_rad_s();
    sample_.truth.acc_bias_m_s2 = sensors_.acc_bias_m_s2();
  }
  source_->observe(time_us_, truth_, sample_.measured);

  if (time_us_ >= next_controller_us_) {
    const double dt_ctrl_s = 1.0 / scenario_.rates.controller_hz;
    const double t_s = math::to_seconds(time_us_);
    CommandRecord rec;
    rec.time_us = time_us_;
    rec.reference = trajectory_.sample(t_s);
    rec.output = controller_.update(source_->nav_state(time_us_), rec.reference, dt_ctrl_s);
    // Rotor speed commands -> voltages through the exact steady state of (3-38) (3-41, 3-44).
    for (int i = 0; i < 4; ++i) {
      voltage_V_(i) = vehicle::clamp_motor_voltage(
          scenario_.vehicle, vehicle::motor_voltage_for_rotor_speed(scenario_.vehicle, rec.output.rotor_speed_cmd_rad_s(i)));
    }
    rec.motor_voltage_V = voltage_V_;
    throttle_ = rec.output.U(0) / max_thrust_N_;
    rec.rotor_speed_rad_s = truth_.rotor_speed_rad_s;
    ++controller_ticks_;
    if (rec.output.saturated[0] || rec.output.saturated[1] || rec.output.saturated[2] || rec.output.saturated[3]) {
      ++saturated_ticks_;
    }
    if (observers.command) observers.command(rec);
    ++controller_tick_index_;
    next_controller_us_ = tick_time_us(scenario_.rates.controller_hz, controller_tick_index_);
  }

  if (time_us_ >= next_log_us_) {
    if (observers.truth) observers.truth(time_us_, truth_, sample_.truth);
    ++log_tick_index_;
    next_log_us_ = tick_time_us(scenario_.rates.log_hz, log_tick_index_);
  }

  ++physics_tick_;
  const std::uint64_t next_us = physics_time_us(physics_tick_);
  const double dt_s = math::to_seconds(next_us - time_us_);
  if (time_us_ >= hold_us_) truth_ = model_.step_rk4(truth_, voltage_V_, dt_s, disturbance_at(time_us_));
  time_us_ = next_us;
}

void Simulator::run(const SimObservers& observers) {
  while (time_us_ < end_time_us_) step(observers);
  if (observers.truth && time_us_ >= next_log_us_) observers.truth(time_us_, truth_, sample_.truth);
}

}  // namespace quadnav::sim
