#pragma once
// Waypoint following (4-3-5): timed waypoints turned into a set-point for the controller.

#include <vector>

#include <Eigen/Core>

namespace quadnav::control {

struct Waypoint {
  double t_s{0.0};                                // time the set-point reaches it [s]
  Eigen::Vector3d position_ned_m{0.0, 0.0, 0.0};  // x_d, y_d, z_d [m]
  double psi_rad{0.0};                            // psi_d [rad], any finite value
};

/// The set-point the controller tracks at one time.
struct Reference {
  Eigen::Vector3d position_ned_m{0.0, 0.0, 0.0};
  Eigen::Vector3d velocity_ned_m_s{0.0, 0.0, 0.0};
  Eigen::Vector3d acceleration_ned_m_s2{0.0, 0.0, 0.0};  // non-zero only in kMinimumJerk
  double psi_rad{0.0};         // in [-pi, pi)
  double psi_rate_rad_s{0.0};  // d psi_d / dt
};

/// A set-point that holds one position and heading.
Reference hold_reference(const Eigen::Vector3d& position_ned_m, double psi_rad);

enum class TrajectoryMode {
  kInterpolated,  // (4-3-5) default: piecewise linear in time, velocity = segment slope
  kDiscrete,      // set-point jumps to waypoint k at t_k, velocity 0
  kMinimumJerk,   // rest-to-rest quintic on each segment: C2, stops at every waypoint
};

class Trajectory {
 public:
  /// Throws std::invalid_argument: empty list, times not strictly increasing, non-finite values.
  explicit Trajectory(std::vector<Waypoint> waypoints,
                      TrajectoryMode mode = TrajectoryMode::kInterpolated);

  /// Set-point at t_s. Before the first waypoint it holds the first, after the last it holds
  /// the last (velocity 0). At a waypoint time the segment that starts there is used, so the
  /// velocity is right-continuous. Yaw moves the short way round. No allocation.
  [[nodiscard]] Reference sample(double t_s) const;

  [[nodiscard]] const std::vector<Waypoint>& waypoints() const { return waypoints_; }
  [[nodiscard]] TrajectoryMode mode() const { return mode_; }
  [[nodiscard]] double start_time_s() const { return waypoints_.front().t_s; }
  [[nodiscard]] double end_time_s() const { return waypoints_.back().t_s; }

 private:
  std::vector<Waypoint> waypoints_;
  TrajectoryMode mode_;
};

}  // namespace quadnav::control
