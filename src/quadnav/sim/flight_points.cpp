#include "quadnav/sim/flight_points.hpp"

#include <cmath>

#include "quadnav/math/time.hpp"
#include "quadnav/sim/simulator.hpp"

namespace quadnav::sim {

std::vector<FlightPoint> sample_flight(const Scenario& scenario, double period_s) {
  Simulator sim(scenario);
  std::vector<FlightPoint> points;
  const auto period_us = math::to_microseconds(period_s);
  std::uint64_t next_us = period_us;
  Eigen::Vector3d gyro_bias(0, 0, 0), acc_bias(0, 0, 0);
  SimObservers obs;
  obs.truth = [&](std::uint64_t, const vehicle::VehicleState&, const sensors::SampleTruth& s) {
    gyro_bias = s.gyro_bias_rad_s;
    acc_bias = s.acc_bias_m_s2;
  };
  while (sim.time_us() < sim.end_time_us()) {
    sim.step(obs);
    if (sim.time_us() >= next_us) {
      FlightPoint p;
      p.t_s = math::to_seconds(sim.time_us());
      p.truth = sim.truth();
      p.specific_force_body_m_s2 = sim.specific_force_body_m_s2();
      p.gyro_bias_rad_s = gyro_bias;
      p.acc_bias_m_s2 = acc_bias;
      points.push_back(p);
      next_us += period_us;
    }
  }
  return points;
}

NavLinearisation nav_linearisation(const FlightPoint& p) {
  NavLinearisation l;
  l.x << p.truth.position_ned_m, p.truth.velocity_body_m_s, p.acc_bias_m_s2, vehicle::euler_rad(p.truth), p.gyro_bias_rad_s;
  l.u << p.truth.rate_body_rad_s + p.gyro_bias_rad_s, p.specific_force_body_m_s2 + p.acc_bias_m_s2;  // (5-2), (5-5)
  return l;
}

}  // namespace quadnav::sim
