#pragma once
// The divergence supervisor of the full filter (docs/reliability.md, "Faults"), after
// Crazyflie's kalman supervisor and PX4 EKF2's innovation-failure resets: when the estimated
// position leaves the room by a margin, or the IR (optionally the magnetometer) NIS averaged over
// a window stays above its chi-square bound for a hold time, the filter is re-initialised from
// the latest measurements (FullFilter::initialise_from_samples) and the reset is reported.
//
// It depends on nothing but the filter and plain samples, so the in-loop estimator can run the
// same object: per sensor sample call add_measurements(), after each update add_nis(), then
// check_and_reset() once per step.

#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/room.hpp"

namespace quadnav::estimation {

struct SupervisorConfig {
  bool enabled{false};             // off by default (the thesis reproduction has none)
  double room_margin_m{0.5};       // position this far outside a wall: diverged
  double nis_window_s{1.0};        // NIS averaged over this window, per kind
  double nis_hold_s{2.0};          // ... above its bound for this long: diverged
  double nis_probability{0.999};   // bound = chi2inv(p, n dof) / n over the n samples in the window
  // The magnetometer's NIS as a trigger. Off by default: a magnet or the motors' field keeps it
  // high while the estimate is right, and a reset would take the disturbed field for the heading.
  bool mag_nis{false};
  double min_interval_s{2.0};      // no second reset sooner (and no NIS trigger) after a reset
  double reinit_window_s{0.2};     // measurements averaged for the reset [s]
};

/// The replay's fault handling besides the filter's own (gates: FullTuning; IMU clipping and gaps:
/// FullTuning::imu_guard).
struct FaultHandlingConfig {
  // IR readings outside [ir_min_m, ir_max_m] are not applied (counted as ir_out_of_range): a
  // plausibility check before the gate. Off by default (the thesis applies every reading); the
  // Sharp sensors' union range is [0.2, 5.5] m (table 7-2).
  double ir_min_m{-std::numeric_limits<double>::infinity()};
  double ir_max_m{std::numeric_limits<double>::infinity()};
  SupervisorConfig supervisor{};
};

struct ResetEvent {
  double t_s{0.0};
  std::string reason;  // "position_outside_room", "ir_nis", "mag_nis"
};

/// What the replay did about faults (summary.json "faults").
struct FaultSummary {
  ImuGuardCounters imu{};
  std::uint64_t ir_out_of_range{0};    // not applied by the plausibility check
  std::uint64_t time_backwards_rows{0};  // rows older than the filter's time: not used
  bool supervisor_enabled{false};
  std::vector<ResetEvent> resets;
  io::JsonObject json() const;
};

class DivergenceSupervisor {
 public:
  DivergenceSupervisor(const SupervisorConfig& config, const math::Room& room);

  /// Keeps the last reinit_window_s of samples for a reset. Non-finite values are ignored.
  void add_measurements(std::uint64_t time_us, const std::optional<Eigen::Vector3d>& acc_m_s2,
                        const std::optional<Eigen::Vector3d>& mag,
                        const std::array<std::optional<double>, math::kIrSensorCount>& ir_m);
  /// The NIS of one update (kind as FullMeasurementKind); NaN (invalid) is ignored.
  void add_nis(int kind, std::uint64_t time_us, double nis, int dof);

  /// Checks the criteria at time_us (the filter's current time) and, if one holds, re-initialises
  /// `filter` from the recent samples (IR ranges in `ir_mask` only, and only those inside the room's
  /// diagonal). Returns the reset, if one was made.
  std::optional<ResetEvent> check_and_reset(std::uint64_t time_us, FullFilter& filter,
                                            std::uint8_t ir_mask = 0x3F);

  const std::vector<ResetEvent>& resets() const { return resets_; }
  const SupervisorConfig& config() const { return config_; }

 private:
  struct Nis {
    std::uint64_t time_us;
    double nis;
  };
  struct Window {
    std::deque<Nis> samples;
    double sum{0.0};
    int dof{0};
  };
  void trim(std::uint64_t time_us);
  bool window_above(const Window& w) const;

  SupervisorConfig config_;
  math::Room room_;
  std::array<Window, kFullKinds> nis_{};
  std::optional<std::uint64_t> ir_above_since_us_, mag_above_since_us_;
  std::optional<std::uint64_t> last_reset_us_;
  struct Meas {
    std::uint64_t time_us;
    std::optional<Eigen::Vector3d> acc, mag;
    std::array<std::optional<double>, math::kIrSensorCount> ir;
  };
  std::deque<Meas> recent_;
  std::vector<ResetEvent> resets_;
};

}  // namespace quadnav::estimation
