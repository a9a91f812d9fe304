#pragma once
// Infrared range sensors X1 X2 Y1 Y2 Z1 Z2 (5-4): in simulation the EXACT distance along the
// sensor's line of sight from its mounting point to the first wall, floor or ceiling of the box
// room (math::first_hit), plus white noise (5-11). No sample outside the sensor's range: the
// range gate is applied to the true distance and the noisy value is never clamped.

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "quadnav/math/room.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/sensors/schedule.hpp"

namespace quadnav::sensors {

/// One physical Sharp ranger: update rate, usable range, noise.
struct IrChannel {
  double rate_hz{70.0};
  double min_range_m{1.00};
  double max_range_m{5.50};
  double noise_sigma_m{0.1};  // App. A-2
  std::uint64_t phase_us{0};
};

/// Sharp GP2Y0A02YK: 20-150 cm (table 7-2), ~26 Hz (5-4-1).
inline constexpr IrChannel kGp2y0a02yk{26.0, 0.20, 1.50, 0.1, 0};
/// Sharp GP2Y0A700K0F: 100-550 cm (table 7-2), ~70 Hz (5-4-1).
inline constexpr IrChannel kGp2y0a700k0f{70.0, 1.00, 5.50, 0.1, 0};

struct IrConfig {
  bool enabled{true};
  IrChannel channel{kGp2y0a700k0f};
  /// A fused pair (9-1-4): a second, short-range sensor on the same axis and mounting point whose
  /// sample is used while the true distance is below switch_distance_m; `channel` above it.
  bool fused_pair{false};
  IrChannel near_channel{kGp2y0a02yk};
  double switch_distance_m{1.0};  // 9-1-4: below 1 m the GP2Y0A02YK, above the GP2Y0A700K0F
  Eigen::Vector3d offset_body_m{0.0, 0.0, 0.0};  // mounting point from the CoG, body axes (App. C)
};

/// Defaults: every sensor a GP2Y0A700K0F at its App. C mounting point; Z1 (down) the fused
/// GP2Y0A700K0F + GP2Y0A02YK pair of the real vehicle (7-3-6, 9-1-4).
IrConfig default_ir_config(math::IrSensor sensor);

/// Exact geometry of one sensor's ray at a pose; nullopt when the mounting point lies outside
/// the room (the vehicle is in a wall), when no physical reading exists.
std::optional<math::RayHit<double>> ir_true_hit(const math::Room& room, math::IrSensor sensor,
                                                const Eigen::Vector3d& offset_body_m,
                                                const Eigen::Vector3d& position_ned_m,
                                                const Eigen::Matrix3d& R_ned_body);

class IrRangeModel {
 public:
  IrRangeModel(math::IrSensor sensor, const IrConfig& config, const math::Room& room);

  struct Reading {
    double range_m;   // measured: true distance + noise (5-11)
    math::Wall wall;  // the wall the ray really hit
  };

  /// Polls both channels' schedules; each channel that is due draws one normal from its own
  /// generator (whether or not it yields a reading), so the noise of the k-th tick does not
  /// depend on the path. Returns a reading when the selected channel is due and the true distance
  /// lies in its range. `near_gen` is used only by a fused pair.
  std::optional<Reading> sample(std::uint64_t time_us, const Eigen::Vector3d& position_ned_m,
                                const Eigen::Matrix3d& R_ned_body, Generator& gen,
                                Generator& near_gen);

  /// A tick without a pose (a recorded trajectory's gap, `quadnav sense`): polls and draws as
  /// sample() does, so the noise of the ticks after it is the same as with the pose known.
  void skip(std::uint64_t time_us, Generator& gen, Generator& near_gen);

  math::IrSensor sensor() const { return sensor_; }
  const IrConfig& config() const { return config_; }
  const RateScheduler& schedule() const { return schedule_; }
  const RateScheduler& near_schedule() const { return near_schedule_; }
  /// Earliest next due time of the channels in use.
  std::uint64_t next_due_us() const;

 private:
  math::IrSensor sensor_;
  IrConfig config_;
  math::Room room_;
  RateScheduler schedule_;
  RateScheduler near_schedule_;
};

}  // namespace quadnav::sensors
