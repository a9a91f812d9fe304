#pragma once
// A scenario: everything one simulated flight needs, from a YAML file (configs/scenario.yaml is
// the commented template with every key) or the built-in default flight.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/control/controller.hpp"
#include "quadnav/control/trajectory.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/sensors/faults.hpp"
#include "quadnav/sensors/suite.hpp"
#include "quadnav/sim/disturbance.hpp"
#include "quadnav/vehicle/params.hpp"

namespace quadnav::sim {

struct InitialState {
  Eigen::Vector3d position_ned_m{1.5, 1.5, -0.3};
  Eigen::Vector3d velocity_body_m_s{0.0, 0.0, 0.0};
  Eigen::Vector3d euler_rad{0.0, 0.0, 0.0};  // phi theta psi
  Eigen::Vector3d rate_body_rad_s{0.0, 0.0, 0.0};
  // Rotor speeds at t = 0; NaN entries mean "hover speed Omega_H" (App. A-1).
  Eigen::Vector4d rotor_speed_rad_s{Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN())};
};

/// The simulated downlink (docs/telemetry.md, "The simulator's stream"): DIR/raw.bin.
struct TelemetryOptions {
  bool raw_bin{false};             // write the downlink byte stream (8-1) to DIR/raw.bin
  double byte_error_rate{0.0};     // [0, 1]: each byte replaced by another with this probability
  double ir_interference_p{0.1};   // [0, 1]: chance an IR update sees another beam (5-4-1)
  // The frame format, by its name: "none" (the thesis's 8-1 frame) or "crc7" (a CRC-7 check byte a
  // frame, docs/telemetry.md). A name, not telemetry::DownlinkCheck: sim does not depend on
  // telemetry; hil maps it (raw_stream_config).
  std::string downlink_check{"none"};
};

struct Rates {
  double physics_hz{1000.0};    // fixed RK4 step (3-9: the thesis's Simulink ran at 100 Hz; we use 1 kHz)
  double controller_hz{100.0};  // App. A-1 sampling period 0.01 s
  double log_hz{100.0};         // truth.csv / commands.csv rows
};

/// What the controller flies on (docs/control.md, "Flying on the estimate").
enum class FlyOn {
  kTruth,     // the true state (as the thesis flew)
  kEstimate,  // the full navigation filter run in the loop on the simulated sensors (sim::EstimatorSource)
};

/// The in-loop full filter of FlyOn::kEstimate (scenario key `estimator`).
struct InLoopEstimatorOptions {
  std::uint8_t ir_mask{0x3F};  // estimation::IrMask: bit s = X1, X2, Y1, Y2, Z1, Z2; all six
  // Key `estimator.profile` (robust, thesis; read before the other keys): the protections of
  // estimation::apply_profile, i.e. `gate` and the `faults` protections below.
  estimation::Profile profile{estimation::Profile::kRobust};
  bool gate{true};             // chi-square innovation gates (the thesis profile: off)
  // The vehicle is held still at its initial state this long before the flight starts while the
  // filter averages its first samples (docs/control.md) [s].
  double init_window_s{1.0};
  // Fault handling as `quadnav estimate`'s (keys `estimator.faults`, `estimator.imu_guard`,
  // docs/reliability.md "Faults"): IR plausibility range, divergence supervisor, end of dead
  // reckoning and fusion timeout per the profile, IMU clipping/gap guard (on; its nominal period is
  // the gyro's sample period).
  estimation::FaultHandlingConfig faults{estimation::profile_faults(estimation::Profile::kRobust)};
  estimation::ImuGuardConfig imu_guard{};
  // Keys `estimator.engine`, `estimator.ukf.*`: the full filter's engine (EKF by default).
  estimation::FilterEngine engine{estimation::FilterEngine::kEkf};
  estimation::UkfOptions ukf{};
};

/// Sets the in-loop estimator's protections (its gate and the faults protections) to profile p's.
void set_estimator_profile(InLoopEstimatorOptions& e, estimation::Profile p);

/// The loops flown with FlyOn::kEstimate (scenario key `controller.on_estimate`, docs/control.md
/// "Flying on the estimate"). The vehicle numbers, tilt limit, thrust floor and rotor limits are
/// `controller`'s.
struct EstimateControllerOptions {
  bool enabled{true};              // false: the `controller` loops (Table 4-1) are flown on the estimate too
  control::EstimateLoops loops{};  // the design for the estimate
};

struct Scenario {
  std::string name{"default-flight"};
  std::string source{"built-in"};  // file it came from
  double duration_s{60.0};
  std::uint64_t seed{1};
  Rates rates{};
  math::Room room{};
  vehicle::VehicleParams vehicle{};
  control::ControllerParams controller{};
  EstimateControllerOptions controller_on_estimate{};  // the loops flown when fly_on is kEstimate
  // The controller's thrust and drag factors b, d (3-35, 3-36) are the hover factors of the model
  // being flown (for the complete model T_BET(Omega_H)/Omega_H^2, 1.5 % above App. A-1's b), as a
  // thrust-stand identification would give; false: App. A-1's printed b and d.
  bool controller_uses_model_hover_factors{true};
  InitialState initial{};
  control::TrajectoryMode trajectory_mode{control::TrajectoryMode::kInterpolated};
  std::vector<control::Waypoint> waypoints{};
  // Pulses on the body; their times count from the release (after any hold, Simulator::hold_us).
  std::vector<Disturbance> disturbances{};
  sensors::SensorConfig sensors{};
  TelemetryOptions telemetry{};
  FlyOn fly_on{FlyOn::kTruth};
  InLoopEstimatorOptions estimator{};
  // Sensor limits and injected faults (keys `sensor_limits`, `faults`; docs/reliability.md).
  sensors::FaultConfig faults{};
};

/// The thesis flight of figures 4-8/4-9 as we reconstruct it (the figures are missing from the
/// text): take-off from 0.3 m to 1.5 m, a closed tour through the 4 x 4 x 4 m room on timed
/// waypoints interpolated in time (4-3-5), with a height change and a 20 deg yaw leg, and a
/// descent back to the start. 60 s.
Scenario default_scenario();

/// Loads a scenario file over the defaults of default_scenario() (every key optional except
/// duration_s and the waypoints). Throws io::InputError naming file, key and line for unknown,
/// missing, mistyped, non-finite or out-of-range values, waypoints outside the room, etc.
Scenario load_scenario(const std::string& path);
Scenario load_scenario_string(const std::string& yaml, const std::string& source_name);

/// A sensor setup alone, in the scenario format (`quadnav sense --setup`): the keys `room`,
/// `sensors` and `seed` over default_scenario()'s, no other key (io::InputError as load_scenario).
struct SensorSetup {
  std::optional<math::Room> room;  // the file's `room`, if it has one
  sensors::SensorConfig sensors;   // its room: `room`, else default_scenario()'s
  std::uint64_t seed{1};
};
/// default_scenario()'s sensors and seed, no room of its own.
SensorSetup default_sensor_setup();
SensorSetup load_sensor_setup(const std::string& path);

/// Checks the cross-field rules (rates, waypoints inside the room, initial state inside the room)
/// and the parameter structs' own validate(); throws std::invalid_argument.
void validate(const Scenario& scenario);

/// The metadata of the logs a flight of this scenario writes (docs/log-format.md): the sensors'
/// setup (sensors::describe), gravity, the IMU's full scale when the sensor limits are on, and
/// where it came from (tool, version, scenario name and file, seed).
records::LogMetadata log_metadata(const Scenario& scenario, const std::string& tool = "quadnav simulate");

/// The k-th tick of a rate: math::tick_time_us (math/time.hpp).
using math::tick_time_us;

}  // namespace quadnav::sim
