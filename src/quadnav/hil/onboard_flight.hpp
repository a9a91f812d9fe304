#pragma once
// Simulator in the loop for the onboard code (issue 4, item 2; thesis ch. 8, App. C): the vehicle
// (complete model, RK4 on a 1 kHz grid, integer microsecond time) is flown by the fixed-point
// filter and controller of quadnav::onboard, scheduled by onboard::MainLoopModel.
//
//   truth ──▶ ADC read of Table 8-1 at its own instant (rate/specific force/field/IR + bias +
//             noise, App. C counts, 10-bit clip) ──▶ MainLoopModel (381-Hz slot: filters, yaw,
//             controller) ──▶ PWM ──▶ duty × battery voltage ──▶ motors (3-38) ──▶ rigid body
//
// Timing (docs/onboard.md, "Simulator in the loop"):
// - The truth is integrated with vehicle::VehicleModel::step_rk4 between "boundaries": the 1 kHz grid, the
//   instants at which the PWM changes (slot iterations, every 2620.8 us) and the start and end of
//   each wrench pulse, so every input is piecewise constant over an RK4 step and applied from
//   the microsecond it changes.
// - Every sample is taken at its own microsecond: the state there is one RK4 step from the last
//   boundary with the inputs held (not committed, so sampling never changes the trajectory).
// - Until release_us the vehicle is held still at its initial state (power-on on the hand), so
//   the loop can receive its first RC frames (20 ms apart) before it flies.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/control/trajectory.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/onboard/host_scaling.hpp"
#include "quadnav/onboard/main_loop.hpp"
#include "quadnav/onboard/navigator.hpp"
#include "quadnav/sensors/imu.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/sim/disturbance.hpp"
#include "quadnav/sim/scenario.hpp"
#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/params.hpp"

namespace quadnav::hil {

/// Sensor errors in SI, before the ADC: sensors::BiasedAxis per gyro and accelerometer channel
/// (5-2, 5-3, 5-5; the walk a rate density). Defaults: App. A-2 (white-noise sigmas, a 1-bit
/// initial bias). The A-2 bias random walk (10 bits) is off by default: read as a rate density it
/// walks the gyro bias by ~45 counts in 20 s, far beyond what the onboard bias state tracks
/// (docs/onboard.md).
struct OnboardSensorErrors {
  Eigen::Vector3d gyro_noise_sigma_rad_s{0.0687, 0.0486, 0.0515};
  Eigen::Vector3d gyro_bias_rad_s{720.0 / 457.0 * onboard::host::kPi / 180.0,
                                  720.0 / 437.0 * onboard::host::kPi / 180.0,
                                  720.0 / 696.0 * onboard::host::kPi / 180.0};  // 1 bit
  Eigen::Vector3d gyro_bias_walk_rad_s_sqrt_s{0.0, 0.0, 0.0};  // rate density; A-2: 10 bits
  Eigen::Vector3d acc_noise_sigma_m_s2{1.5247, 1.5376, 1.0};
  Eigen::Vector3d acc_bias_m_s2{9.81 / 100.0, 9.81 / 100.0, 9.81 / 100.0};  // 1 bit
  Eigen::Vector3d acc_bias_walk_m_s2_sqrt_s{0.0, 0.0, 0.0};  // rate density; A-2: 9.81/10
  Eigen::Vector3d mag_noise_sigma{0.0056, 0.0068, 0.0024};   // A-2, fraction of |field|
  double ir_noise_sigma_m{0.1};
};

/// The magnetometer (MicroMag3, body FRD axes, 16-bit counts).
struct OnboardMagField {
  double magnitude_counts{2000.0};  // our assumption (the thesis gives no count scale)
  // Figure 5-3's text (~60 deg down, ~0 deg declination); A-2 prints the pair swapped.
  double inclination_rad{60.0 * onboard::host::kPi / 180.0};
  double declination_rad{0.0};
};

/// A Sharp ranger's (9-1) curve d = a / counts + b, inverted: counts = a / (d - b) (App. C).
struct IrAdcCurve {
  double a_count_m{905.65};  // App. C GP2Y0A700K0F
  double b_m{-0.015};        // App. C
  // The part's specified range (table 7-2): readings outside are not ranges (below the minimum
  // the output falls again and the 10-bit ADC rails at 0.87 m), so the navigation filter drops them.
  double min_range_m{1.0};
  double max_range_m{5.5};
};

struct OnboardInitialState {
  Eigen::Vector3d position_ned_m{2.0, 2.0, -2.0};  // room centre, 2 m above the floor
  Eigen::Vector3d velocity_body_m_s{0.0, 0.0, 0.0};
  Eigen::Vector3d euler_rad{0.0, 0.0, 0.0};
  Eigen::Vector3d rate_body_rad_s{0.0, 0.0, 0.0};
};

/// The navigation task on the flight computer (issue 16 items 3, 4; onboard/navigator.hpp): the
/// 15-state navigation filter and the position control (4-5...4-10) flown on its estimate along
/// the waypoints. Off: the thesis's vehicle (attitude only, the sticks fly it).
struct OnboardNavigationConfig {
  bool enabled{false};
  std::vector<control::Waypoint> waypoints{};  // times from power-on; empty: hold the initial position
  control::TrajectoryMode trajectory_mode{control::TrajectoryMode::kInterpolated};
  // Loops, rates and limits; the vehicle's numbers (hover PWM, PWM range, angle units, gravity)
  // and the lead (1.5 periods) are filled from the flight (navigator_params()).
  onboard::PositionControlParams control{};
  std::uint8_t step_slots{37};  // 10.31 Hz (docs/onboard.md, "Schedule")
  std::uint8_t ir_push_slots{5};
  std::uint8_t ir_present{0x3F};  // bit s: IR sensor s (X1, X2, Y1, Y2, Z1, Z2) is read by the filter
  // The filter's initial error sigmas of position, velocity and attitude around the initial state
  // (the vehicle is placed at a known spot, still and level). The biases' are those the static
  // zero leaves (navigator_params()): its mean's noise sigma / sqrt(static_zero_samples) and its
  // rounding to a count, count / sqrt(12).
  std::array<double, 3> initial_sigma{0.05, 0.05, 0.02};
};

struct OnboardFlightConfig {
  std::uint64_t duration_us{20'000'000};
  std::uint64_t seed{1};                   // one generator per sensor, from sensors::stream_seed
  std::uint64_t physics_period_us{1000};   // 1 kHz RK4 grid (as Simulator)
  std::uint64_t release_us{100'000};       // held still until then (5 RC frames)
  vehicle::VehicleParams vehicle{};        // complete model by default
  math::Room room{};
  OnboardInitialState initial{};

  onboard::FlightParams onboard{};         // Table 8-3 gains, mode = rate_and_angle
  // Section 8-2: p_m and A_ym are "corrected for the ADC bias using a static measurement". Before
  // t = 0 the vehicle, still at its initial attitude, is sampled this many times per channel
  // (gyro x, y, z, accelerometer x, y) and the rounded means replace onboard.zero. 0: keep
  // onboard.zero as given (the A-2 bias is then left to the filter's bias state).
  std::uint32_t static_zero_samples{1024};
  onboard::MainLoopTiming timing{};
  onboard::host::AppCScale scale{};        // App. C factors of the simulated ADC
  // The true ADC count at zero input (the onboard static zero is onboard.zero).
  std::array<std::uint16_t, 3> gyro_null_counts{512, 512, 512};
  std::array<std::uint16_t, 3> acc_null_counts{512, 512, 512};
  OnboardSensorErrors errors{};
  OnboardMagField mag{};
  bool ir_enabled{true};                   // channels 1..6 = IR X1, X2, Y1, Y2, Z1, Z2
  std::array<IrAdcCurve, math::kIrSensorCount> ir_curves{};
  double battery_V{11.1};                  // 3-cell LiPo; PWM duty x battery = motor voltage
  double battery_volts_per_count{15.0 / 1023.0};  // placeholder divider (not in the thesis)

  // RC sticks. Throttle 0 = hover_throttle_ticks(*this); the sticks are centred by default.
  onboard::RcCommand rc{0, 3000, 3000, 3000};
  std::function<onboard::RcCommand(std::uint64_t time_us)> rc_schedule;  // overrides rc if set
  double yaw_setpoint_rad{0.0};  // psi_d, magnetic heading (8-10: the thesis uses 0)

  // Optional height feedback of (8-10) fed with the true z and z_dot (mm), gains in
  // onboard.control.gains.height_q8 / climb_rate_q8. Off, as flown in the thesis.
  bool height_feedback{false};
  double height_setpoint_z_ned_m{std::numeric_limits<double>::quiet_NaN()};  // NaN: initial z

  std::vector<sim::Disturbance> disturbances{};  // times from power-on; each must start at or after release_us

  // The Sharp sensors' output update [Hz]: each holds a reading (range and noise at its update)
  // between updates, as the real ones do (26...70 Hz). 0: every ADC read sees a new reading.
  double ir_update_hz{0.0};
  OnboardNavigationConfig navigation{};

  /// Throws std::invalid_argument naming the first bad field ("OnboardFlightConfig.x ...").
  void validate() const;
};

/// A scenario flown on the flight computer with its navigation task (`quadnav simulate --fly-on
/// onboard`): the scenario's vehicle, room, seed, duration, initial state and disturbances, its
/// waypoints as the tour (times shifted by the power-on hold release_us, like the disturbances),
/// the IR sensors' update rate (the fastest fitted), and the onboard defaults for everything the
/// scenario does not describe (ADC, App. C scales, A-2 sensor errors, Table 8-3 inner loops).
OnboardFlightConfig onboard_flight_config(const sim::Scenario& scenario);

/// Rotor speed at which the four rotors of `params`' model carry the weight at rest (the
/// complete model's blade-element thrust; Omega_H for the simplified one).
double hover_rotor_speed_rad_s(const vehicle::VehicleParams& params);

/// The PWM compare value (not rounded) whose duty cycle gives the hover voltage of (3-38).
double hover_pwm(const OnboardFlightConfig& config);

/// Throttle ticks whose U_throttle (8-10) is the integer PWM nearest to hover_pwm().
/// Throws std::invalid_argument if hover is outside the throttle or PWM range.
std::uint16_t hover_throttle_ticks(const OnboardFlightConfig& config);

/// The navigation task's parameters for this flight: the filter's world, sensor scales, IR curves
/// and noise densities from the flight's own sensor errors (per slot reading), the position
/// control's vehicle numbers; zero: the static zero of the six IMU channels.
onboard::NavigatorParams navigator_params(const OnboardFlightConfig& config, const std::array<std::uint16_t, 6>& zero);

/// The navigation filter's initial error sigmas (15, NavIndex order) for this flight: position,
/// velocity and attitude from navigation.initial_sigma, the biases from the static zero's own
/// errors (or the sensors' biases when static_zero_samples is 0).
std::array<double, 15> navigation_initial_sigma(const OnboardFlightConfig& config);

/// One navigation step as flown (at its handover).
struct OnboardNavRecord {
  std::uint64_t time_us{0};
  vehicle::VehicleState truth{};       // at time_us
  onboard::NavState estimate{};        // the filter at time_us
  onboard::PositionReference reference{};  // what the step's command aims at (time_us + lead)
  onboard::PositionCommand command{};  // computed now, in effect from the next handover
  // The biases the filter estimates, true: the sensor's bias plus (ADC null - static zero) counts.
  Eigen::Vector3d true_gyro_bias_rad_s{0, 0, 0};
  Eigen::Vector3d true_acc_bias_m_s2{0, 0, 0};
};

/// One 381-Hz slot as flown.
struct OnboardSlotRecord {
  std::uint64_t time_us{0};                 // the slot's iteration (end of channel 8)
  std::uint32_t loop_index{0};
  vehicle::VehicleState truth{};            // at time_us
  Eigen::Vector3d truth_euler_rad{0, 0, 0};
  Eigen::Vector3d filter_euler_rad{0, 0, 0};  // phi, theta from the filters, psi magnetic
  Eigen::Vector2d filter_bias_rad_s{0, 0};    // lambda_p, lambda_q
  Eigen::Vector3d gyro_bias_rad_s{0, 0, 0};   // the simulated sensor's true bias
  onboard::SlotInput input{};
  onboard::SlotOutput output{};
  Eigen::Vector4d motor_voltage_V{0, 0, 0, 0};  // applied from time_us on
};

struct OnboardObservers {
  std::function<void(const OnboardSlotRecord&)> slot;
  std::function<void(const onboard::LoopEvent&)> loop;  // every main-loop iteration (downlink)
  std::function<void(std::uint64_t time_us, const vehicle::VehicleState&)> physics;  // 1 kHz grid
  std::function<void(const OnboardNavRecord&)> nav;  // every navigation step
};

/// Counts of 10-bit ADC readings that hit a rail (0 or 1023) since the start.
struct AdcClipCounts {
  std::uint64_t gyro{0};
  std::uint64_t acc{0};
  std::uint64_t ir{0};
};

class OnboardFlight {
 public:
  /// Validates the config (std::invalid_argument), and the onboard parameters.
  explicit OnboardFlight(const OnboardFlightConfig& config);

  /// Runs the loop until end_time_us: every sample requested at or before it is taken. The
  /// trajectory does not depend on how a flight is cut into run_until calls.
  void run_until(std::uint64_t end_time_us, const OnboardObservers& observers = {});
  /// run_until(config.duration_us).
  void run(const OnboardObservers& observers = {});

  [[nodiscard]] std::uint64_t time_us() const { return now_us_; }
  /// The true state at time_us().
  [[nodiscard]] vehicle::VehicleState truth() const;
  [[nodiscard]] const onboard::MainLoopModel& loop() const { return loop_; }
  [[nodiscard]] const OnboardFlightConfig& config() const { return config_; }
  [[nodiscard]] std::uint16_t throttle_ticks() const { return throttle_ticks_; }
  [[nodiscard]] const Eigen::Vector4d& motor_voltage_V() const { return voltage_V_; }
  [[nodiscard]] const AdcClipCounts& adc_clips() const { return clips_; }
  [[nodiscard]] std::uint64_t slots() const { return slots_; }
  /// The static zero the onboard code flies with (measured, or onboard.zero).
  [[nodiscard]] const onboard::SensorZero& sensor_zero() const { return loop_.params().zero; }
  /// The filter state in SI: [phi, theta] and the biases [lambda_p, lambda_q].
  [[nodiscard]] Eigen::Vector2d filter_angles_rad() const;
  [[nodiscard]] Eigen::Vector2d filter_bias_rad_s() const;
  /// The navigation task (navigation.enabled), else null.
  [[nodiscard]] const onboard::Navigator* navigator() const { return loop_.navigator(); }
  [[nodiscard]] const onboard::NavigatorParams& navigator_params() const { return nav_params_; }

 private:
  std::int32_t sample(onboard::Input input, std::uint64_t time_us);
  onboard::SensorZero measure_static_zero(std::array<std::uint16_t, 6>* nav_zero);
  void commit_boundaries_up_to(std::uint64_t time_us);
  const vehicle::VehicleState& state_at(std::uint64_t time_us);
  void set_voltages(std::uint64_t time_us, const Eigen::Vector4d& voltage_V);
  std::uint64_t next_boundary_after(std::uint64_t time_us) const;
  onboard::RcCommand rc_at(std::uint64_t time_us) const;
  void update_outer_loop(std::uint64_t time_us);
  void start_navigation(const std::array<std::uint16_t, 6>& zero);
  void set_nav_reference(std::uint64_t handover_us);
  double ir_reading_m(int sensor, std::uint64_t time_us);

  OnboardFlightConfig config_;
  vehicle::VehicleModel model_;  // built once from config_.vehicle
  onboard::MainLoopModel loop_;
  std::uint16_t throttle_ticks_{0};
  Eigen::Vector3d mag_ned_counts_{0, 0, 0};
  double height_setpoint_z_m_{0.0};

  // The truth at the last boundary, and the inputs held from it.
  vehicle::VehicleState x_seg_{};
  std::uint64_t t_seg_us_{0};
  Eigen::Vector4d voltage_V_{0, 0, 0, 0};
  // The last sampled instant (state one RK4 step from x_seg_), and its specific force.
  vehicle::VehicleState x_sample_{};
  std::uint64_t t_sample_us_{std::numeric_limits<std::uint64_t>::max()};
  std::uint64_t now_us_{0};
  const OnboardObservers* observers_{nullptr};  // set during run_until
  bool calibrating_{false};                     // static zero measurement: held still
  bool started_{false};                         // the t = 0 state was reported

  // One generator per sensor (streams 0..3 of the seed). The gyro and accelerometer errors are
  // the sensors module's model, one axis per ADC channel (each read at its own microsecond), with
  // the time up to which each axis's bias has walked.
  sensors::Generator gyro_gen_;
  sensors::Generator acc_gen_;
  sensors::Generator mag_gen_;
  sensors::Generator ir_gen_;
  std::array<sensors::BiasedAxis, 3> gyro_axes_;
  std::array<sensors::BiasedAxis, 3> acc_axes_;
  std::array<std::uint64_t, 3> gyro_walk_us_{0, 0, 0};
  std::array<std::uint64_t, 3> acc_walk_us_{0, 0, 0};

  AdcClipCounts clips_{};
  std::uint64_t slots_{0};

  // The navigation task (owned here, run by loop_) and the tour it flies.
  onboard::NavigatorParams nav_params_{};
  std::unique_ptr<onboard::Navigator> navigator_;
  std::optional<control::Trajectory> trajectory_;
  std::uint64_t nav_period_us_{0};  // step_slots slots, rounded (reference times only)
  // The Sharp sensors' held readings (ir_update_hz > 0): the range and when the next comes.
  std::array<double, math::kIrSensorCount> ir_held_m_{};
  std::array<std::uint64_t, math::kIrSensorCount> ir_next_us_{};
};

}  // namespace quadnav::hil
