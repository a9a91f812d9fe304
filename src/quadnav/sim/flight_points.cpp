#include "quadnav/sim/flight_points.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "quadnav/io/error.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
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

std::vector<TimedLinearisation> trajectory_points(const records::ReferenceLog& log, std::size_t& every_n,
                                                 double gravity_m_s2) {
  const std::size_t n = log.rows.size();
  if (n < 3) throw io::InputError(log.file, 0, "t_s", "the trajectory needs at least 3 rows, has " + std::to_string(n));
  for (const records::ReferenceRow& r : log.rows) {
    const auto need = [&](bool has, const char* columns) {
      if (!has) {
        throw io::InputError(log.file, r.line, columns,
                             std::string("missing or incomplete: the trajectory needs position (x_m, y_m, z_m), body "
                                         "velocity (u_m_s, v_m_s, w_m_s), Euler angles (phi_rad, theta_rad, psi_rad) "
                                         "and body rates (p_rad_s, q_rad_s, r_rad_s) on every row; this row lacks ") +
                                 columns);
      }
    };
    need(r.position_ned_m.has_value(), "x_m, y_m, z_m");
    need(r.velocity_body_m_s.has_value(), "u_m_s, v_m_s, w_m_s");
    need(r.euler_rad.has_value(), "phi_rad, theta_rad, psi_rad");
    need(r.rate_body_rad_s.has_value(), "p_rad_s, q_rad_s, r_rad_s");
  }
  if (every_n == 0) {
    const double dt = math::to_seconds(log.rows.back().time_us - log.rows.front().time_us) / static_cast<double>(n - 1);
    every_n = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / dt)));
  }
  const auto rot = [&](std::size_t k) { return Eigen::Matrix3d(math::dcm_from_euler(*log.rows[k].euler_rad)); };
  const auto v_ned = [&](std::size_t k) { return Eigen::Vector3d(rot(k) * *log.rows[k].velocity_body_m_s); };  // (3-4)
  std::vector<TimedLinearisation> pts;
  for (std::size_t k = 0; k < n; k += every_n) {
    const records::ReferenceRow& r = log.rows[k];
    // Central difference inside, one-sided at the ends.
    const std::size_t a = k == 0 ? 0 : k - 1;
    const std::size_t b = k + 1 < n ? k + 1 : k;
    const double dt = math::to_seconds(log.rows[b].time_us - log.rows[a].time_us);
    const Eigen::Vector3d acc_ned = (v_ned(b) - v_ned(a)) / dt;
    const Eigen::Vector3d f_body = math::specific_force_body_from_ned(rot(k), acc_ned, gravity_m_s2);  // (5-4)
    const Eigen::Vector3d bg = r.gyro_bias_rad_s.value_or(Eigen::Vector3d::Zero());
    const Eigen::Vector3d ba = r.acc_bias_m_s2.value_or(Eigen::Vector3d::Zero());
    TimedLinearisation p;
    p.t_s = math::to_seconds(r.time_us);
    p.l.x << *r.position_ned_m, *r.velocity_body_m_s, ba, *r.euler_rad, bg;
    p.l.u << *r.rate_body_rad_s + bg, f_body + ba;  // (5-2), (5-5)
    pts.push_back(p);
  }
  return pts;
}

}  // namespace quadnav::sim
