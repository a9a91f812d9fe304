#pragma once
// Helpers shared by the estimation tests: random states, a smooth analytic flight, Gaussian draws.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "quadnav/estimation/ahrs_model.hpp"
#include "quadnav/estimation/nav_model.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/room.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"

namespace quadnav::estimation::test {

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * math::uniform01(rng);
}

/// A generic navigation state inside the room: random attitude (|phi|, |theta| < 0.6 rad, any
/// psi unless max_psi is given), velocities, biases; position at least `margin` from the walls.
inline NavModel::StateVector random_nav_state(std::mt19937_64& rng, const math::Room& room,
                                              double margin = 0.5, double max_psi = std::numbers::pi,
                                              double max_tilt = 0.6) {
  NavModel::StateVector x;
  x(kNavX) = uniform(rng, margin, room.x_room_m - margin);
  x(kNavY) = uniform(rng, margin, room.y_room_m - margin);
  x(kNavZ) = uniform(rng, -room.z_room_m + margin, -margin);
  for (int i = kNavU; i <= kNavW; ++i) x(i) = uniform(rng, -2.0, 2.0);
  for (int i = kNavBiasAx; i <= kNavBiasAz; ++i) x(i) = uniform(rng, -0.5, 0.5);
  x(kNavPhi) = uniform(rng, -max_tilt, max_tilt);
  x(kNavTheta) = uniform(rng, -max_tilt, max_tilt);
  x(kNavPsi) = uniform(rng, -max_psi, max_psi);
  for (int i = kNavBiasP; i <= kNavBiasR; ++i) x(i) = uniform(rng, -0.1, 0.1);
  return x;
}

inline NavModel::InputVector random_nav_input(std::mt19937_64& rng) {
  NavModel::InputVector u;
  for (int i = 0; i < 3; ++i) u(i) = uniform(rng, -1.0, 1.0);
  u(3) = uniform(rng, -3.0, 3.0);
  u(4) = uniform(rng, -3.0, 3.0);
  u(5) = uniform(rng, -12.0, -7.0);
  return u;
}

inline AhrsModel::StateVector random_ahrs_state(std::mt19937_64& rng) {
  AhrsModel::StateVector x;
  x(kAhrsPhi) = uniform(rng, -0.8, 0.8);
  x(kAhrsTheta) = uniform(rng, -0.8, 0.8);
  x(kAhrsPsi) = uniform(rng, -std::numbers::pi, std::numbers::pi);
  for (int i = kAhrsBiasP; i <= kAhrsBiasR; ++i) x(i) = uniform(rng, -0.1, 0.1);
  return x;
}

/// A smooth analytic flight inside the room: p(t) = p0 + a sin(w t + c), eta(t) = eta0 + b sin(...),
/// with exact derivatives, so the IMU truth follows from the kinematics of (6-30) without any
/// integration error: V = R^T p_dot, omega = E^-1 eta_dot, f = R^T (p_ddot - g_ned) (5-4).
struct TruthSample {
  Eigen::Vector3d position_ned_m;
  Eigen::Vector3d velocity_body_m_s;
  Eigen::Vector3d euler_rad;
  Eigen::Vector3d rate_body_rad_s;
  Eigen::Vector3d specific_force_body_m_s2;
  Eigen::Matrix3d R_ned_body;
};

class SmoothFlight {
 public:
  explicit SmoothFlight(std::mt19937_64& rng, const math::Room& room = {}, double amplitude_m = 0.6,
                        double tilt_rad = 0.15, double yaw_rad = 0.4) {
    p0_ = Eigen::Vector3d(0.5 * room.x_room_m, 0.5 * room.y_room_m, -0.5 * room.z_room_m);
    for (int i = 0; i < 3; ++i) {
      pa_(i) = amplitude_m * uniform(rng, 0.5, 1.0);
      pw_(i) = uniform(rng, 0.3, 0.8);
      pc_(i) = uniform(rng, 0.0, 2.0 * std::numbers::pi);
      ea_(i) = (i == 2 ? yaw_rad : tilt_rad) * uniform(rng, 0.5, 1.0);
      ew_(i) = uniform(rng, 0.4, 1.2);
      ec_(i) = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    }
    e0_ = Eigen::Vector3d(0.0, 0.0, uniform(rng, -0.3, 0.3));
  }

  TruthSample at(double t, double g = 9.806) const {
    TruthSample s;
    Eigen::Vector3d pd, pdd, ed;
    for (int i = 0; i < 3; ++i) {
      const double ap = pw_(i) * t + pc_(i);
      s.position_ned_m(i) = p0_(i) + pa_(i) * std::sin(ap);
      pd(i) = pa_(i) * pw_(i) * std::cos(ap);
      pdd(i) = -pa_(i) * pw_(i) * pw_(i) * std::sin(ap);
      const double ae = ew_(i) * t + ec_(i);
      s.euler_rad(i) = e0_(i) + ea_(i) * std::sin(ae);
      ed(i) = ea_(i) * ew_(i) * std::cos(ae);
    }
    s.R_ned_body = math::dcm_from_euler(s.euler_rad(0), s.euler_rad(1), s.euler_rad(2));
    s.velocity_body_m_s = s.R_ned_body.transpose() * pd;
    s.rate_body_rad_s = math::body_rate_matrix(s.euler_rad(0), s.euler_rad(1)) * ed;
    s.specific_force_body_m_s2 = math::specific_force_body_from_ned(s.R_ned_body, pdd, g);  // (5-4)
    return s;
  }

 private:
  Eigen::Vector3d p0_, pa_, pw_, pc_, e0_, ea_, ew_, ec_;
};

/// x ~ N(mean, P) with the given sampler.
template <int N>
Eigen::Matrix<double, N, 1> draw(const Eigen::Matrix<double, N, 1>& mean,
                                 const Eigen::Matrix<double, N, N>& P, std::mt19937_64& rng,
                                 math::NormalSampler& normal) {
  const Eigen::Matrix<double, N, N> L = P.llt().matrixL();
  Eigen::Matrix<double, N, 1> n;
  for (int i = 0; i < N; ++i) n(i) = normal(rng);
  return mean + L * n;
}

inline Eigen::Vector3d draw3(const Eigen::Vector3d& variance, std::mt19937_64& rng,
                             math::NormalSampler& normal) {
  return Eigen::Vector3d(std::sqrt(variance(0)) * normal(rng), std::sqrt(variance(1)) * normal(rng),
                         std::sqrt(variance(2)) * normal(rng));
}

}  // namespace quadnav::estimation::test
