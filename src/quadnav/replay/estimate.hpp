#pragma once
// Runs the AHRS or the full navigation filter over a sensor log (offline, `quadnav estimate`):
// IMU rows drive the prediction, every other sensor is applied as it arrives at its own time,
// and against a reference the errors, RMSE per state, NEES and NIS with their chi-square bounds.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/config.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/estimation/supervisor.hpp"
#include "quadnav/estimation/validity.hpp"

namespace quadnav::replay {

enum class FilterKind { kAhrs, kFull };
using estimation::GyroHold;

/// Where a config key was given (file, 1-based line).
struct KeyOrigin {
  std::string file;
  std::size_t line{0};
};

struct EstimateConfig {
  FilterKind filter{FilterKind::kFull};
  estimation::IrMask ir{estimation::kAllIr};  // IR sensors the full filter uses
  estimation::AhrsSetup ahrs_setup{};
  estimation::AhrsTuning ahrs_tuning{estimation::profile_ahrs_tuning(estimation::Profile::kRobust)};
  estimation::FullSetup full_setup{};
  // The protections (gates, the AHRS's magnetometer gate, IR plausibility, supervisor, end of dead
  // reckoning, fusion timeout) of `profile`: robust by default; `profile: thesis`
  // (configs/thesis.yaml) for the reproduction.
  estimation::Profile profile{estimation::Profile::kRobust};
  estimation::FullTuning full_tuning{estimation::profile_tuning(estimation::Profile::kRobust)};
  // Samples averaged to initialise (the vehicle is assumed at rest over this window) [s].
  double init_window_s{0.1};
  // Real logs: the reference field from the init window (inclination of the levelled field,
  // heading = magnetic north) instead of the setup's inclination/declination.
  bool estimate_mag_reference{false};
  // Skip the first seconds of the run in the RMSE/NEES statistics (convergence) [s].
  double score_after_s{0.0};
  // AHRS: the initial gyro bias is the mean gyro of the init window (else zero).
  bool init_gyro_bias_from_window{false};
  // The init window must be still: an InputError if any gyro sample in it exceeds this rate
  // [rad/s] (inf: no check, the thesis's assumption).
  double init_max_rate_rad_s{std::numeric_limits<double>::infinity()};
  GyroHold gyro_hold{GyroHold::kPrevious};  // both filters: which IMU sample drives the step into row k
  // How long before its time stamp an IMU sample describes the motion [s] (its filters' group delay,
  // or its clock against the log's other sensors): run_estimate reads the gyro and accelerometer
  // at t + imu_delay_s for the row at t (with_imu_delay). 0: as logged.
  double imu_delay_s{0.0};
  // Full filter: IR plausibility range and the divergence supervisor (supervisor.hpp).
  estimation::FaultHandlingConfig faults{estimation::profile_faults(estimation::Profile::kRobust)};
  // When a run is ok, degraded or invalid (estimation/validity.hpp).
  estimation::VerdictConfig verdict{};
  // The keys of the config file that describe the log's world (room.*, magnetometer.*, the IMU
  // guard's limits), by dotted name, with where they were given: resolve_setup compares them
  // with the log's metadata (replay/setup.hpp).
  std::map<std::string, KeyOrigin> setup_keys;
};

/// The defaults with the protections of profile p.
EstimateConfig estimate_config_for(estimation::Profile p);

/// Loads an estimation config (YAML; unknown keys are errors, see docs/configuration.md) over the
/// defaults of `base`; a `profile` key first replaces base's protections by that profile's.
EstimateConfig load_estimate_config(const std::string& path, EstimateConfig base = {});



struct StateScore {
  std::string name;
  int state{0};  // index into the filter's state vector (NavIndex / AhrsIndex)
  double rmse{0.0};
  std::uint64_t samples{0};
};

struct KindStats {
  std::string name;
  std::uint64_t accepted{0}, rejected{0}, invalid{0};
  std::uint64_t ambiguous{0};  // UKF engine: skipped, the sigma points' rays meet different walls
  // AHRS real-data options: samples whose R was inflated (downweighted), samples not used by the
  // motion / disturbance checks before the gate (rejected_by_check; not in `rejected`).
  std::uint64_t downweighted{0}, rejected_by_check{0};
  double mean_nis{0.0};
  int dof{0};
  math::Interval nis_bounds{};  // 95 % for the mean NIS over the accepted+rejected samples
};

struct EstimateSummary {
  std::string filter;
  std::string engine;  // full filter: "ekf" or "ukf" (FullTuning::engine); AHRS: "ekf"
  // The input files (records::SensorLog::file, records::ReferenceLog::file; "" if none), for `quadnav report`.
  std::string sensors_file, reference_file;
  std::uint64_t rows{0};          // estimate.csv rows
  std::uint64_t scored_rows{0};   // rows compared with the reference
  std::vector<StateScore> rmse;   // per state present in the reference, in state order
  // RMS of the 3-D error norm of each group the reference has (NaN where it has none): position
  // (= position_rmse_m), body velocity, accelerometer bias, gyro bias.
  double velocity_rmse_m_s{0.0};
  double acc_bias_rmse_m_s2{0.0};
  double gyro_bias_rmse_rad_s{0.0};
  // Attitude error of the BROAD metric (error quaternion in the earth frame), over the scored rows
  // (the `moving` rows if the reference marks them) [rad].
  double attitude_total_rmse_rad{0.0};
  double attitude_heading_rmse_rad{0.0};
  double attitude_inclination_rmse_rad{0.0};
  double position_rmse_m{0.0};
  // RMS over the three Euler angles (wrapped): not the attitude RMSE, which is the whole angle of
  // the error (attitude_total_rmse_rad) in every command and file (issue 17 item 6)
  double euler_rms_rad{0.0};
  // NEES of the states the reference has (all of them for a simulator truth).
  double mean_nees{0.0};
  int nees_dof{0};
  math::Interval nees_bounds{};
  // The attitude (earth-frame error, 3 dof) and the position (3 dof) on their own, over the scored
  // rows that have them: the mean NEES and the share of rows inside the 99 % chi-square bound of
  // one row (a filter whose sigma means something has about 99 % there; issue 15 item 4).
  struct Consistency {
    std::uint64_t rows{0};
    double mean_nees{std::numeric_limits<double>::quiet_NaN()};
    double inside_99{std::numeric_limits<double>::quiet_NaN()};
  };
  Consistency attitude_consistency, position_consistency;
  std::vector<KindStats> measurements;
  std::uint64_t skipped_rows{0};
  Eigen::Vector3d mag_reference_ned{0, 0, 0};
  double mag_reference_norm{std::numeric_limits<double>::quiet_NaN()};  // data unit; NaN: none
  double init_max_rate_rad_s{0.0};      // largest gyro norm in the init window
  Eigen::Vector3d init_gyro_mean_rad_s{0, 0, 0};
  std::optional<estimation::AhrsCounters> ahrs_counters;  // AHRS runs: the real-data checks
  estimation::FaultSummary faults{};  // full filter: clipping, gaps, out-of-range readings, resets
  std::optional<io::JsonObject> setup;  // where the setup came from (SetupReport::json), when resolved
  std::string profile;                  // the protections' profile
  estimation::VerdictBuilder::Result verdict;
  std::optional<std::pair<double, double>> window_s;  // --window: the log's rows replayed [s]
  double imu_delay_s{0.0};               // EstimateConfig::imu_delay_s
  std::uint64_t imu_cells_unread{0};     // gyro or acc cells the delay left empty (with_imu_delay)
  io::JsonObject json() const;
};

struct EstimateRun {
  records::EstimateSchema schema;         // the filter's (FilterRunner::schema)
  std::vector<std::vector<double>> rows;  // schema.columns() order; NaN = empty cell
  records::ErrorSchema error_schema;      // errors.csv: one row per scored row (none without a reference)
  std::vector<std::vector<double>> error_rows;
  EstimateSummary summary;
};

/// What a caller of run_estimate sees of the run beyond estimate.csv: called once when the filter
/// has been initialised (sample: nullptr) and after every step that used its sample, with the
/// runner as that step left it (the filter with its full covariance; for the full filter,
/// FullRunner::stepper). The Monte Carlo and smoother tests keep P there, from the one pipeline.
using StepObserver = std::function<void(const records::SensorSample* sample, const estimation::FilterRunner& runner)>;

/// The log with each row's gyro and accelerometer read delay_s after the row's time, linearly between
/// the sensor's two samples around it (config key imu_delay_s). Nothing is invented: across a gap of
/// more than two periods a row takes the nearer sample if it is within half a period, else none;
/// before the first and after the last sample a row has none. With a guard (the full filter's
/// FullTuning::imu_guard), an axis of a neighbour at its clip level is passed on as it is, so the
/// guard sees it clipped; a non-finite value stays non-finite.
/// `unread`, when given, counts the gyro and accelerometer cells of the log left empty so.
records::SensorLog with_imu_delay(const records::SensorLog& log, double delay_s,
                                  const estimation::ImuGuardConfig* guard = nullptr, std::uint64_t* unread = nullptr);

/// Throws io::InputError when the log cannot initialise the filter (no accelerometer or
/// magnetometer samples in the init window, ...).
EstimateRun run_estimate(const records::SensorLog& log, const EstimateConfig& config, const records::ReferenceLog* reference = nullptr,
                         const StepObserver& observe = nullptr);

/// `quadnav estimate --window SPEC`: keeps only the log's rows in the window and returns it [s].
/// SPEC is FROM:TO in seconds of the log's clock (either side may be empty: the log's first or last
/// row), or `reference`: from the reference's first to its last row with a position or an attitude
/// (e.g. where a motion-capture system saw the body; a semi-real log's ranges exist only there).
/// Throws io::InputError (key --window) for a malformed SPEC, `reference` without a reference, or a
/// window that leaves no row.
std::pair<double, double> apply_window(records::SensorLog& log, const std::string& spec,
                                       const records::ReferenceLog* reference);

/// estimate.csv and summary.json in out_dir, atomically.
void write_estimate(const EstimateRun& run, const std::string& out_dir);

}  // namespace quadnav::replay
