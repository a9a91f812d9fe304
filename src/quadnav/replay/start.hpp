#pragma once
// A filter started on a log as `quadnav estimate` starts it, for a caller that steps it sample by
// sample itself (the Python module's quadnav.Filter) and for run_estimate, which steps it over the
// whole log: one start, so that a stepped filter is the batch run's, bit for bit.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/replay/estimate.hpp"

namespace quadnav::replay {

/// The filter of config.filter initialised from the log's init window (config.init_window_s,
/// StillWindow), behind its runner, which has held the window's rows; step it from next_row on.
/// The runner refers to the filter it holds: a StartedRun stays where start_run put it.
struct StartedRun {
  std::optional<estimation::AhrsFilter> ahrs;
  std::optional<estimation::FullFilter> nav;
  std::unique_ptr<estimation::FilterRunner> runner;
  std::size_t next_row{0};
  std::uint64_t init_time_us{0};           // the last row of the init window
  double init_max_rate_rad_s{0.0};         // largest gyro norm in the window
  Eigen::Vector3d init_gyro_mean_rad_s{0, 0, 0};
  Eigen::Vector3d mag_reference_ned{0, 0, 0};
  std::optional<double> mag_reference_norm;  // AHRS: data unit, when the setup has one

  StartedRun() = default;
  StartedRun(const StartedRun&) = delete;
  StartedRun& operator=(const StartedRun&) = delete;
};

/// Throws io::InputError as run_estimate does when the log cannot start the filter (no
/// accelerometer or magnetometer sample in the init window, a window that is not still, ...), and
/// (key imu_delay_s) when config.imu_delay_s is set but the log is not the delayed one
/// (with_imu_delay, which run_estimate applies and says so with `imu_delayed`): a filter stepped
/// sample by sample reads no sample ahead.
std::unique_ptr<StartedRun> start_run(const records::SensorLog& log, const EstimateConfig& config,
                                      bool imu_delayed = false);

}  // namespace quadnav::replay
