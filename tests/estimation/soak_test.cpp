// Numerics soak (issue 7 item 4): 10^6 IMU steps of each filter on a synthetic flight (no
// simulator: a smooth random truth, the IMU at 1 kHz, the magnetometer at 100 Hz, the IR ranges
// at 70 Hz), P checked symmetric, finite and positive definite every 1000 steps; and a NaN or Inf
// in any input never reaches the state.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "quadnav/estimation/ahrs_filter.hpp"
#include "quadnav/estimation/full_filter.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "numerics.hpp"

namespace quadnav::estimation {
namespace {

constexpr double kG = 9.806;
constexpr std::uint64_t kSteps = 1000000;
constexpr std::uint64_t kImuPeriodUs = 1000;   // 1 kHz
constexpr std::uint64_t kMagEvery = 10;        // 100 Hz
constexpr double kIrPeriodUs = 1e6 / 70.0;     // 70 Hz

double normal(std::mt19937_64& rng) { return math::standard_normal(rng); }

/// A smooth random flight: each coordinate a sum of three sinusoids with random frequencies
/// (position 0.02..0.3 Hz, attitude 0.02..1 Hz) and phases; tilt within +-0.5 rad, yaw spinning slowly, position inside the room.
class SyntheticTruth {
 public:
  explicit SyntheticTruth(std::mt19937_64& rng) {
    for (std::size_t k = 0; k < coeffs_.size(); ++k) {
      // Position up to 0.3 Hz (accelerations ~1 m/s^2, as a flight), attitude up to 1 Hz.
      const double f_max = k < 3 ? 0.3 : 1.0;
      for (auto& t : coeffs_[k]) {
        t.f = 2.0 * std::numbers::pi * (0.02 + (f_max - 0.02) * math::uniform01(rng));
        t.phase = 2.0 * std::numbers::pi * math::uniform01(rng);
      }
    }
  }
  // Channel k at time t and its derivative: amp * mean of the three sinusoids.
  void eval(int k, double t, double amp, double& v, double& d) const {
    v = d = 0.0;
    for (const auto& term : coeffs_[static_cast<std::size_t>(k)]) {
      v += amp / 3.0 * std::sin(term.f * t + term.phase);
      d += amp / 3.0 * term.f * std::cos(term.f * t + term.phase);
    }
  }
  struct Sample {
    Eigen::Vector3d p, p_dot, euler, euler_dot;
  };
  Sample at(double t) const {
    Sample s;
    const double amp[6] = {1.0, 1.0, 0.6, 0.5, 0.5, 1.0};
    for (int k = 0; k < 3; ++k) eval(k, t, amp[k], s.p(k), s.p_dot(k));
    for (int k = 0; k < 3; ++k) eval(3 + k, t, amp[3 + k], s.euler(k), s.euler_dot(k));
    s.p += Eigen::Vector3d(2.0, 2.0, -2.0);
    s.euler(2) = math::wrap_pi(s.euler(2) + 0.1 * t);
    s.euler_dot(2) += 0.1;
    return s;
  }

 private:
  struct Term {
    double f{0}, phase{0};
  };
  std::array<std::array<Term, 3>, 6> coeffs_{};
};

struct Imu {
  Eigen::Vector3d gyro, acc, mag;
  NavModel::StateVector x;
};

// The exact IMU of the truth at t (rates from (3-2) inverted, specific force (5-4) by a central
// difference of the body velocity), plus white noise.
Imu imu_at(const SyntheticTruth& truth, double t, const Eigen::Vector3d& m_ned, std::mt19937_64& rng) {
  const auto s = truth.at(t);
  const Eigen::Matrix3d R = math::dcm_from_euler(s.euler(0), s.euler(1), s.euler(2));
  const Eigen::Vector3d w = math::body_rate_matrix(s.euler(0), s.euler(1)) * s.euler_dot;
  const Eigen::Vector3d V = R.transpose() * s.p_dot;
  constexpr double h = 1e-4;
  auto vel = [&](double tt) {
    const auto q = truth.at(tt);
    return Eigen::Vector3d(math::dcm_from_euler(q.euler(0), q.euler(1), q.euler(2)).transpose() * q.p_dot);
  };
  const Eigen::Vector3d V_dot = (vel(t + h) - vel(t - h)) / (2.0 * h);
  Imu out;
  out.acc = math::specific_force_body(V_dot, w, V, math::gravity_body(R, kG));  // (5-4)
  out.gyro = w;
  for (int k = 0; k < 3; ++k) {
    out.gyro(k) += 0.02 * normal(rng);
    out.acc(k) += 0.3 * normal(rng);
  }
  out.mag = R.transpose() * m_ned;
  for (int k = 0; k < 3; ++k) out.mag(k) += 0.005 * normal(rng);
  out.x.setZero();
  out.x.segment<3>(kNavX) = s.p;
  out.x.segment<3>(kNavU) = V;
  out.x.segment<3>(kNavPhi) = s.euler;
  return out;
}

template <class Matrix>
void expect_spd(const Matrix& P, std::uint64_t step, double& min_eig_seen) {
  ASSERT_TRUE(P.allFinite()) << "step " << step;
  const double asym = (P - P.transpose()).cwiseAbs().maxCoeff();
  ASSERT_LE(asym, 1e-12 * P.cwiseAbs().maxCoeff()) << "step " << step;
  const double lo = quadnav::test::min_symmetric_eigenvalue(P);
  min_eig_seen = std::min(min_eig_seen, lo);
  ASSERT_GT(lo, 0.0) << "step " << step;
}

TEST(Soak, FullFilterMillionStepsKeepsCovarianceSpdAndFinite) {
  std::mt19937_64 rng(20260707);
  const SyntheticTruth truth(rng);
  FullFilter f;
  const Eigen::Vector3d m_ned = f.mag_reference_ned();
  const Imu i0 = imu_at(truth, 0.0, m_ned, rng);
  FullFilter::Ranges ranges{};
  for (int s = 0; s < 6; ++s) {
    Eigen::Matrix<double, 1, 1> h;
    Eigen::Matrix<double, 1, 15> H;
    if (f.ir_measurement(s).evaluate(i0.x, h, H)) ranges[static_cast<std::size_t>(s)] = h(0);
  }
  f.initialise_from_samples(0, i0.acc, i0.mag, ranges);
  double min_eig = std::numeric_limits<double>::infinity();
  double next_ir_us = kIrPeriodUs;
  std::uint64_t ir_updates = 0, mag_updates = 0;
  Imu imu = i0;
  double max_pos_err = 0.0;
  for (std::uint64_t k = 1; k <= kSteps; ++k) {
    const std::uint64_t t_us = k * kImuPeriodUs;
    f.predict(t_us, imu.gyro, imu.acc);  // the previous sample held (6-10)
    const double t = static_cast<double>(t_us) * 1e-6;
    imu = imu_at(truth, t, m_ned, rng);
    if (k % kMagEvery == 0) {
      f.update_mag(imu.mag);
      ++mag_updates;
    }
    if (static_cast<double>(t_us) >= next_ir_us) {
      next_ir_us += kIrPeriodUs;
      for (int s = 0; s < 6; ++s) {
        Eigen::Matrix<double, 1, 1> h;
        Eigen::Matrix<double, 1, 15> H;
        if (f.ir_measurement(s).evaluate(imu.x, h, H) && h(0) < 5.5) {
          f.update_ir(s, h(0) + 0.1 * normal(rng));
          ++ir_updates;
        }
      }
    }
    if (k % 1000 == 0) {
      expect_spd(f.covariance(), k, min_eig);
      ASSERT_TRUE(f.state().allFinite()) << "step " << k;
      max_pos_err = std::max(max_pos_err, (f.state().segment<3>(kNavX) - imu.x.segment<3>(kNavX)).norm());
    }
  }
  EXPECT_GT(ir_updates, 300000u);
  EXPECT_EQ(mag_updates, kSteps / kMagEvery);
  // The estimate followed the truth (a lost filter could still be SPD).
  EXPECT_LT(max_pos_err, 0.3);  // measured 0.076 m
  RecordProperty("min_eigenvalue", std::to_string(min_eig));
  RecordProperty("max_position_error_m", std::to_string(max_pos_err));
  std::printf("full soak: min eigenvalue %.3g, max position error %.3f m\n", min_eig, max_pos_err);
}

TEST(Soak, AhrsFilterMillionStepsKeepsCovarianceSpdAndFinite) {
  std::mt19937_64 rng(777);
  const SyntheticTruth truth(rng);
  AhrsFilter f;
  const Eigen::Vector3d m_ned = f.setup().reference_ned();
  const Imu i0 = imu_at(truth, 0.0, m_ned, rng);
  f.initialise_from_samples(0, i0.acc, i0.mag);
  double min_eig = std::numeric_limits<double>::infinity();
  Imu imu = i0;
  double max_att_err = 0.0;
  for (std::uint64_t k = 1; k <= kSteps; ++k) {
    const std::uint64_t t_us = k * kImuPeriodUs;
    f.predict(t_us, imu.gyro);
    imu = imu_at(truth, static_cast<double>(t_us) * 1e-6, m_ned, rng);
    if (k % kMagEvery == 0) {
      f.update_accel(imu.acc);
      f.update_mag(imu.mag);
    }
    if (k % 1000 == 0) {
      expect_spd(f.covariance(), k, min_eig);
      ASSERT_TRUE(f.state().allFinite()) << "step " << k;
      for (int a = 0; a < 3; ++a) {
        max_att_err = std::max(max_att_err, std::abs(math::wrap_pi(f.state()(kAhrsPhi + a) - imu.x(kNavPhi + a))));
      }
    }
  }
  // The static-accelerometer model sees the flight's accelerations: a few degrees, not lost.
  EXPECT_LT(max_att_err, 0.3);  // measured 0.156 rad
  RecordProperty("min_eigenvalue", std::to_string(min_eig));
  std::printf("ahrs soak: min eigenvalue %.3g, max attitude error %.3f rad\n", min_eig, max_att_err);
}

// ---------------------------------------------------------------------------------------------
// Non-finite inputs never reach the state.

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

FullFilter started_full() {
  FullFilter f;
  FullFilter::Ranges r{2.0, 2.0, 2.0, 2.0, 1.0, 3.0};
  const Eigen::Vector3d m = f.mag_reference_ned();
  f.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), m, r, 10);
  f.predict(1000, Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0, 0, -kG));
  return f;
}

TEST(NonFiniteInputs, FullFilterGyroAndAccNeverReachTheState) {
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (int axis = 0; axis < 6; ++axis) {
      FullFilter f = started_full();
      const auto x0 = f.state();
      const auto P0 = f.covariance();
      Eigen::Vector3d g(0.01, 0, 0), a(0, 0, -kG);
      (axis < 3 ? g : a)(axis % 3) = bad;
      EXPECT_THROW(f.predict(2000, g, a), std::invalid_argument);
      EXPECT_EQ(f.state(), x0);
      EXPECT_EQ(f.covariance(), P0);
      EXPECT_EQ(*f.time_us(), 1000u);  // the step was not taken: the next good one spans it
      f.predict(2000, Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0, -kG));
      EXPECT_TRUE(f.state().allFinite());
    }
  }
}

TEST(NonFiniteInputs, FullFilterMagAndIrAreCountedInvalid) {
  for (const double bad : {kNaN, kInf, -kInf}) {
    FullFilter f = started_full();
    const auto x0 = f.state();
    const auto P0 = f.covariance();
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d m = f.mag_reference_ned();
      m(axis) = bad;
      EXPECT_EQ(f.update_mag(m).status, UpdateStatus::kInvalid);
    }
    for (int s = 0; s < 6; ++s) EXPECT_EQ(f.update_ir(s, bad).status, UpdateStatus::kInvalid);
    EXPECT_EQ(f.state(), x0);
    EXPECT_EQ(f.covariance(), P0);
    EXPECT_EQ(f.stats(kFullMag).invalid, 3u);
    for (int s = 0; s < 6; ++s) EXPECT_EQ(f.stats(static_cast<FullMeasurementKind>(ir_kind(s))).invalid, 1u);
    // A zero field (normalised to NaN) is also refused.
    EXPECT_EQ(f.update_mag(Eigen::Vector3d::Zero()).status, UpdateStatus::kInvalid);
    EXPECT_EQ(f.state(), x0);
  }
}

TEST(NonFiniteInputs, AhrsGyroAccAndMagNeverReachTheState) {
  for (const double bad : {kNaN, kInf, -kInf}) {
    AhrsFilter f;
    f.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), f.setup().reference_ned(), 10);
    f.predict(1000, Eigen::Vector3d(0.01, 0, 0));
    const auto x0 = f.state();
    const auto P0 = f.covariance();
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d g(0.01, 0, 0);
      g(axis) = bad;
      EXPECT_THROW(f.predict(2000, g), std::invalid_argument);
      Eigen::Vector3d a(0, 0, -kG);
      a(axis) = bad;
      EXPECT_EQ(f.update_accel(a).status, UpdateStatus::kInvalid);
      Eigen::Vector3d m = f.setup().reference_ned();
      m(axis) = bad;
      EXPECT_EQ(f.update_mag(m).status, UpdateStatus::kInvalid);
    }
    EXPECT_EQ(f.state(), x0);
    EXPECT_EQ(f.covariance(), P0);
    EXPECT_EQ(*f.time_us(), 1000u);
  }
}

TEST(NonFiniteInputs, InitialisationRefusesNonFiniteSamples) {
  FullFilter f;
  FullFilter::Ranges r{2.0, 2.0, 2.0, 2.0, 1.0, 3.0};
  EXPECT_ANY_THROW(f.initialise_from_samples(0, Eigen::Vector3d(0, kNaN, -kG), f.mag_reference_ned(), r));
  EXPECT_FALSE(f.initialised());
  EXPECT_ANY_THROW(f.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), Eigen::Vector3d(kInf, 0, 0), r));
  EXPECT_FALSE(f.initialised());
  // A non-finite range is left out, as a missing one.
  FullFilter g;
  FullFilter::Ranges missing = r;
  missing[2].reset();
  g.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), g.mag_reference_ned(), missing);
  for (const double bad : {kNaN, kInf}) {
    r[2] = bad;
    f.initialise_from_samples(0, Eigen::Vector3d(0, 0, -kG), f.mag_reference_ned(), r);
    EXPECT_TRUE(f.state().allFinite());
    EXPECT_EQ(f.state(), g.state());
    EXPECT_EQ(f.covariance(), g.covariance());
  }
}

}  // namespace
}  // namespace quadnav::estimation
