#pragma once
// External wrench pulses on the body (a hit on a motor hub, 8-5; a gust), in integer
// microseconds as every other time of the program. One type for both loops: sim::Simulator
// (scenario key `disturbances`, times in s at the YAML edge, counted from the release) and
// hil::OnboardFlight (times from power-on).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "quadnav/vehicle/dynamics.hpp"
#include "quadnav/vehicle/params.hpp"

namespace quadnav::sim {

/// An external wrench held over [start_us, start_us + duration_us).
struct Disturbance {
  std::uint64_t start_us{0};
  std::uint64_t duration_us{0};
  vehicle::ExternalWrench wrench{};

  [[nodiscard]] bool active_at(std::uint64_t time_us) const {
    return time_us >= start_us && time_us - start_us < duration_us;
  }
  [[nodiscard]] std::uint64_t end_us() const { return start_us + duration_us; }
};

/// The sum of the disturbances active at time_us, in list order.
vehicle::ExternalWrench wrench_at(const std::vector<Disturbance>& disturbances, std::uint64_t time_us);

/// A pure torque pulse (body axes).
Disturbance torque_pulse(const Eigen::Vector3d& torque_body_Nm, std::uint64_t start_us, std::uint64_t duration_us);

/// "A hit on a motor hub" (8-5): force_body_N applied at the hub of rotor `rotor` (0..3 = motors
/// 1..4, hub at vehicle::rotor_position_body_m), i.e. that force on the CoG plus the torque r x F.
/// Throws std::invalid_argument for a bad rotor index.
Disturbance hub_hit(const vehicle::VehicleParams& params, int rotor, const Eigen::Vector3d& force_body_N,
                    std::uint64_t start_us, std::uint64_t duration_us);

/// Throws std::invalid_argument naming the first bad entry ("disturbances[i].duration_us must be
/// > 0"): a zero duration, an end past 2^64 us, a non-finite force or torque.
void validate(const std::vector<Disturbance>& disturbances);

}  // namespace quadnav::sim
