#pragma once
// The fixed-rate closed loop (design "Data flow"): trajectory -> controller -> mixer -> motor
// voltages -> vehicle (RK4), with sensors sampled on their own schedules. Integer-microsecond
// time throughout; the controller reads its state from a StateSource (the truth by default),
// so an estimator can be put in the loop without touching it.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "quadnav/control/controller.hpp"
#include "quadnav/control/nav_state.hpp"
#include "quadnav/control/trajectory.hpp"
#include "quadnav/sensors/suite.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav::sim {

/// The true state as the controller would like to see it.
control::NavState nav_state_from_truth(const vehicle::VehicleState& truth);

/// The controller's parameters as the simulator flies them: the scenario's loops (those of
/// controller.on_estimate when flown on the estimate) with the vehicle's numbers (mass, b, d,
/// the motors' top speed). sim::validate checks them, so that a vehicle that cannot hover is an
/// input error of the scenario, not a failure in the middle of the flight.
control::ControllerParams controller_params_for(const Scenario& s);

/// Where the controller's state comes from.
class StateSource {
 public:
  virtual ~StateSource() = default;
  /// Called at every physics step with the sensors that sampled at that step (possibly none),
  /// before the controller (if it ticks at this step) asks for nav_state().
  virtual void observe(std::uint64_t time_us, const vehicle::VehicleState& truth,
                       const records::SensorSample& sample) = 0;
  virtual control::NavState nav_state(std::uint64_t time_us) const = 0;
  /// How long the vehicle must be held still at its initial state before it flies (e.g. while an
  /// estimator averages its first samples). The Simulator holds it until then (no physics, no
  /// controller ticks, sensors sampling the still vehicle) and delays the trajectory and the
  /// disturbances by this time. 0: no hold (read once, at construction).
  virtual std::uint64_t hold_us() const { return 0; }
};

/// The truth, unchanged (the thesis flew its controller on the true state).
class TruthSource final : public StateSource {
 public:
  void observe(std::uint64_t, const vehicle::VehicleState& truth, const records::SensorSample&) override {
    truth_ = truth;  // converted only when the controller asks (it ticks 10x less often)
  }
  control::NavState nav_state(std::uint64_t) const override { return nav_state_from_truth(truth_); }

 private:
  vehicle::VehicleState truth_{};
};

/// What the loop did at one controller tick.
struct CommandRecord {
  std::uint64_t time_us{0};
  control::ControllerOutput output{};
  control::Reference reference{};
  Eigen::Vector4d motor_voltage_V{0, 0, 0, 0};
  Eigen::Vector4d rotor_speed_rad_s{0, 0, 0, 0};  // actual, at the tick
};

/// Observers the loop calls; each is optional. Sensor samples are reported only when some sensor
/// sampled; the truth observer gets the latest sample's truth (the sensors' true biases).
struct SimObservers {
  std::function<void(std::uint64_t time_us, const vehicle::VehicleState&, const sensors::SampleTruth&)> truth;
  std::function<void(const CommandRecord&)> command;
  std::function<void(const sensors::SimulatedSample&)> sensors;
};

class Simulator {
 public:
  /// Validates the scenario (std::invalid_argument). `source` may be null: the truth is used.
  explicit Simulator(const Scenario& scenario, std::unique_ptr<StateSource> source = nullptr);

  /// Advances one physics step (and the controller and sensors when they are due).
  void step(const SimObservers& observers = {});
  /// Runs until the scenario's duration, then reports the final state to `observers.truth`.
  void run(const SimObservers& observers = {});

  [[nodiscard]] std::uint64_t time_us() const { return time_us_; }
  [[nodiscard]] std::uint64_t end_time_us() const { return end_time_us_; }
  [[nodiscard]] const vehicle::VehicleState& truth() const { return truth_; }
  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  [[nodiscard]] const control::Trajectory& trajectory() const { return trajectory_; }
  [[nodiscard]] const StateSource& source() const { return *source_; }
  [[nodiscard]] std::uint64_t controller_ticks() const { return controller_ticks_; }
  /// The source's hold (StateSource::hold_us): the flight starts then; the run lasts it longer.
  [[nodiscard]] std::uint64_t hold_us() const { return hold_us_; }
  [[nodiscard]] std::uint64_t saturated_ticks() const { return saturated_ticks_; }
  /// Truth logging schedule (log_hz): true when the truth is due at the current time.
  [[nodiscard]] bool log_due() const { return time_us_ >= next_log_us_; }
  /// Specific force (5-4) at the current state with the current voltages.
  [[nodiscard]] Eigen::Vector3d specific_force_body_m_s2() const;
  /// What the fault stage (scenario `sensor_limits`, `faults`) did so far.
  [[nodiscard]] const sensors::FaultCounters& fault_counters() const { return faults_.counters(); }

 private:
  vehicle::ExternalWrench disturbance_at(std::uint64_t time_us) const;
  /// tick_time_us(physics_hz, k), without its division when the period is a whole number of us.
  std::uint64_t physics_time_us(std::uint64_t k) const;

  Scenario scenario_;
  control::Trajectory trajectory_;
  vehicle::VehicleModel model_;  // built once from scenario_.vehicle (after validate(scenario))
  control::CascadedController controller_;
  sensors::SensorSuite sensors_;
  sensors::FaultStage faults_;           // after the sensor models, its own random stream
  double max_thrust_N_{0.0};             // 4 b Omega_max^2, for the throttle of mag_throttle
  double throttle_{0.0};                 // last commanded U1 / max_thrust_N_
  std::unique_ptr<StateSource> source_;
  vehicle::VehicleState truth_{};
  Eigen::Vector4d voltage_V_{0, 0, 0, 0};
  sensors::SimulatedSample sample_{};
  bool sample_empty_{false};             // sample_ holds no sensor value (only time and biases)
  std::uint64_t next_sensor_us_{0};      // sensors_.next_sample_time_us(), which only sample() moves
  std::uint64_t physics_period_us_{0};   // exact physics period, or 0: see physics_time_us()
  std::uint64_t hold_us_{0};             // held still before this time (StateSource::hold_us)

  std::uint64_t time_us_{0};
  std::uint64_t end_time_us_{0};
  std::uint64_t physics_tick_{0};
  std::uint64_t controller_tick_index_{0};
  std::uint64_t next_controller_us_{0};
  std::uint64_t log_tick_index_{0};
  std::uint64_t next_log_us_{0};
  std::uint64_t controller_ticks_{0};
  std::uint64_t saturated_ticks_{0};
};

}  // namespace quadnav::sim
