#include "quadnav/sim/disturbance.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace quadnav::sim {

vehicle::ExternalWrench wrench_at(const std::vector<Disturbance>& disturbances, std::uint64_t time_us) {
  vehicle::ExternalWrench w;
  for (const Disturbance& d : disturbances) {
    if (!d.active_at(time_us)) continue;
    w.force_body_N += d.wrench.force_body_N;
    w.torque_body_Nm += d.wrench.torque_body_Nm;
  }
  return w;
}

Disturbance torque_pulse(const Eigen::Vector3d& torque_body_Nm, std::uint64_t start_us, std::uint64_t duration_us) {
  Disturbance d;
  d.start_us = start_us;
  d.duration_us = duration_us;
  d.wrench.torque_body_Nm = torque_body_Nm;
  return d;
}

Disturbance hub_hit(const vehicle::VehicleParams& params, int rotor, const Eigen::Vector3d& force_body_N,
                    std::uint64_t start_us, std::uint64_t duration_us) {
  if (rotor < 0 || rotor > 3) {
    throw std::invalid_argument("hub_hit: rotor must be 0..3 (motors 1..4), got " + std::to_string(rotor));
  }
  Disturbance d;
  d.start_us = start_us;
  d.duration_us = duration_us;
  d.wrench.force_body_N = force_body_N;
  d.wrench.torque_body_Nm = vehicle::rotor_position_body_m(params, rotor).cross(force_body_N);  // r x F
  return d;
}

void validate(const std::vector<Disturbance>& disturbances) {
  constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    const Disturbance& d = disturbances[i];
    const std::string name = "disturbances[" + std::to_string(i) + "].";
    if (d.duration_us == 0) throw std::invalid_argument(name + "duration_us must be > 0");
    if (d.start_us > kNever - d.duration_us) throw std::invalid_argument(name + "start_us overflows with its duration");
    if (!d.wrench.force_body_N.allFinite()) throw std::invalid_argument(name + "wrench.force_body_N must be finite");
    if (!d.wrench.torque_body_Nm.allFinite()) throw std::invalid_argument(name + "wrench.torque_body_Nm must be finite");
  }
}

}  // namespace quadnav::sim
