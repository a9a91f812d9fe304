#include "quadnav/control/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include "quadnav/math/rotation.hpp"

namespace quadnav::control {

Reference hold_reference(const Eigen::Vector3d& position_ned_m, double psi_rad) {
  Reference ref;
  ref.position_ned_m = position_ned_m;
  ref.psi_rad = math::wrap_pi(psi_rad);
  return ref;
}

Trajectory::Trajectory(std::vector<Waypoint> waypoints, TrajectoryMode mode)
    : waypoints_(std::move(waypoints)), mode_(mode) {
  if (waypoints_.empty()) {
    throw std::invalid_argument("Trajectory: the waypoint list is empty");
  }
  for (std::size_t k = 0; k < waypoints_.size(); ++k) {
    const Waypoint& w = waypoints_[k];
    const std::string where = "Trajectory: waypoint " + std::to_string(k);
    if (!std::isfinite(w.t_s)) throw std::invalid_argument(where + ": t_s is not finite");
    if (!w.position_ned_m.allFinite()) {
      throw std::invalid_argument(where + ": position_ned_m is not finite");
    }
    if (!std::isfinite(w.psi_rad)) throw std::invalid_argument(where + ": psi_rad is not finite");
    if (k > 0 && !(w.t_s > waypoints_[k - 1].t_s)) {
      throw std::invalid_argument(where + ": t_s = " + std::to_string(w.t_s) +
                                  " is not after the previous waypoint's " +
                                  std::to_string(waypoints_[k - 1].t_s));
    }
  }
}

Reference Trajectory::sample(double t_s) const {
  if (std::isnan(t_s)) throw std::invalid_argument("Trajectory::sample: t_s is NaN");
  const Waypoint& first = waypoints_.front();
  const Waypoint& last = waypoints_.back();
  if (t_s < first.t_s) return hold_reference(first.position_ned_m, first.psi_rad);
  if (t_s >= last.t_s) return hold_reference(last.position_ned_m, last.psi_rad);

  // Segment k: t_k <= t < t_{k+1}. upper_bound gives the first waypoint after t.
  const auto next = std::upper_bound(
      waypoints_.begin(), waypoints_.end(), t_s,
      [](double t, const Waypoint& w) { return t < w.t_s; });
  const Waypoint& w1 = *next;
  const Waypoint& w0 = *(next - 1);

  if (mode_ == TrajectoryMode::kDiscrete) return hold_reference(w0.position_ned_m, w0.psi_rad);

  const double duration_s = w1.t_s - w0.t_s;
  const double tau = (t_s - w0.t_s) / duration_s;  // in [0, 1)
  const Eigen::Vector3d delta_m = w1.position_ned_m - w0.position_ned_m;
  const double dpsi_rad = math::wrap_pi(w1.psi_rad - w0.psi_rad);  // the short way round

  // Shape s(tau) and its time derivatives: linear, or the rest-to-rest minimum-jerk quintic.
  double s = tau;
  double s_dot = 1.0 / duration_s;
  double s_ddot = 0.0;
  if (mode_ == TrajectoryMode::kMinimumJerk) {
    const double t2 = tau * tau;
    const double t3 = t2 * tau;
    s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    s_dot = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / duration_s;
    s_ddot = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration_s * duration_s);
  }

  Reference ref;
  ref.position_ned_m = w0.position_ned_m + s * delta_m;
  ref.velocity_ned_m_s = s_dot * delta_m;
  ref.acceleration_ned_m_s2 = s_ddot * delta_m;
  ref.psi_rad = math::wrap_pi(w0.psi_rad + s * dpsi_rad);
  ref.psi_rate_rad_s = s_dot * dpsi_rad;
  return ref;
}

}  // namespace quadnav::control
