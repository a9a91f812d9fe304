// Gyroscope and accelerometer models (5-2...5-5) with App. A-2 defaults.

#include "quadnav/sensors/imu.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/sensors/random.hpp"

namespace {

using Eigen::Vector3d;
using quadnav::sensors::AccelConfig;
using quadnav::sensors::AccelModel;
using quadnav::sensors::BiasWalkModel;
using quadnav::sensors::Generator;
using quadnav::sensors::GyroConfig;
using quadnav::sensors::GyroModel;
using quadnav::sensors::make_generator;

constexpr std::uint64_t kPeriod100HzUs = 10'000;

struct Moments {
  Vector3d mean = Vector3d::Zero();
  Vector3d stddev = Vector3d::Zero();
};

template <typename Model>
Moments sample_moments(Model& model, const Vector3d& truth, int n, Generator& gen) {
  Vector3d s1 = Vector3d::Zero(), s2 = Vector3d::Zero();
  int got = 0;
  for (int k = 0; k < n; ++k) {
    const auto m = model.sample(static_cast<std::uint64_t>(k) * kPeriod100HzUs, truth, gen);
    if (!m) continue;
    ++got;
    s1 += *m;
    s2 += m->cwiseProduct(*m);
  }
  EXPECT_EQ(got, n);
  Moments r;
  r.mean = s1 / n;
  r.stddev = (s2 / n - r.mean.cwiseProduct(r.mean)).cwiseSqrt() * std::sqrt(n / (n - 1.0));
  return r;
}

// Mean within 3 standard errors (sigma / sqrt N) of truth + bias, std within 3 standard errors
// (sigma / sqrt 2N) of the configured sigma.
void expect_moments(const Moments& m, const Vector3d& expected_mean, const Vector3d& sigma, int n) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.mean(i), expected_mean(i), 3.0 * sigma(i) / std::sqrt(n)) << "axis " << i;
    EXPECT_NEAR(m.stddev(i), sigma(i), 3.0 * sigma(i) / std::sqrt(2.0 * n)) << "axis " << i;
  }
}

TEST(Imu, DefaultsAreAppendixA2) {
  const GyroConfig g;
  const double deg = std::numbers::pi / 180.0;
  EXPECT_DOUBLE_EQ(g.initial_bias_rad_s.x(), 720.0 / 457.0 * deg);
  EXPECT_DOUBLE_EQ(g.initial_bias_rad_s.y(), 720.0 / 437.0 * deg);
  EXPECT_DOUBLE_EQ(g.initial_bias_rad_s.z(), 720.0 / 696.0 * deg);
  EXPECT_DOUBLE_EQ(g.bias_walk_sigma.x(), 10.0 * 720.0 / 457.0 * deg);
  EXPECT_EQ(g.noise_sigma_rad_s, Vector3d(0.0687, 0.0486, 0.0515));
  EXPECT_DOUBLE_EQ(g.rate_hz, 100.0);
  const AccelConfig a;
  EXPECT_EQ(a.noise_sigma_m_s2, Vector3d(1.5247, 1.5376, 1.0));
  EXPECT_EQ(a.initial_bias_m_s2, Vector3d::Constant(9.81 / 100.0));
  EXPECT_EQ(a.bias_walk_sigma, Vector3d::Constant(9.81 / 10.0));
}

TEST(Imu, GyroNoiseStatistics) {
  GyroConfig c;
  c.bias_walk_sigma.setZero();  // a constant bias: the mean is truth + initial bias
  GyroModel gyro(c);
  Generator gen = make_generator(11, 0);
  const Vector3d rate(0.3, -0.2, 1.1);
  constexpr int kN = 100000;
  expect_moments(sample_moments(gyro, rate, kN, gen), rate + c.initial_bias_rad_s,
                 c.noise_sigma_rad_s, kN);
  EXPECT_EQ(gyro.bias_rad_s(), c.initial_bias_rad_s);
}

TEST(Imu, AccelNoiseStatistics) {
  AccelConfig c;
  c.bias_walk_sigma.setZero();
  AccelModel acc(c);
  Generator gen = make_generator(12, 1);
  const Vector3d f(1.0, -2.0, -9.806);
  constexpr int kN = 100000;
  expect_moments(sample_moments(acc, f, kN, gen), f + c.initial_bias_m_s2, c.noise_sigma_m_s2, kN);
}

// Monte Carlo over independent walks: Var(bias(t) - bias(0)) = sigma^2 t (rate density) or
// sigma^2 dt t (held rate), linear in t. The sample variance of N runs has standard error
// sqrt(2/N) relative; accept 4 of them.
void check_walk_variance(BiasWalkModel model, double rate_hz) {
  GyroConfig c;
  c.walk_model = model;
  c.rate_hz = rate_hz;
  c.noise_sigma_rad_s.setZero();
  const auto period_us = static_cast<std::uint64_t>(std::llround(1e6 / rate_hz));
  const double dt = static_cast<double>(period_us) * 1e-6;
  const std::vector<int> checkpoints{25, 50, 100, 200};  // samples after the first
  constexpr int kRuns = 3000;
  std::vector<Vector3d> sum_sq(checkpoints.size(), Vector3d::Zero());
  for (int run = 0; run < kRuns; ++run) {
    GyroModel gyro(c);
    Generator gen = make_generator(1000 + static_cast<std::uint64_t>(run), 0);
    std::size_t next = 0;
    for (int k = 0; k <= checkpoints.back(); ++k) {
      ASSERT_TRUE(gyro.sample(static_cast<std::uint64_t>(k) * period_us, Vector3d::Zero(), gen));
      if (k == checkpoints[next]) {
        const Vector3d d = gyro.bias_rad_s() - c.initial_bias_rad_s;
        sum_sq[next] += d.cwiseProduct(d);
        ++next;
      }
    }
  }
  for (std::size_t j = 0; j < checkpoints.size(); ++j) {
    const double t = checkpoints[j] * dt;
    for (int i = 0; i < 3; ++i) {
      const double sigma = c.bias_walk_sigma(i);
      const double expected =
          model == BiasWalkModel::kRateDensity ? sigma * sigma * t : sigma * sigma * dt * t;
      const double var = sum_sq[j](i) / kRuns;  // the mean is known to be zero
      EXPECT_NEAR(var / expected, 1.0, 4.0 * std::sqrt(2.0 / kRuns))
          << "t = " << t << " s, axis " << i;
    }
  }
}

TEST(Imu, BiasRandomWalkVarianceGrowsLinearlyRateDensity) {
  check_walk_variance(BiasWalkModel::kRateDensity, 100.0);
  check_walk_variance(BiasWalkModel::kRateDensity, 381.0);  // dt-independent in this model
}

TEST(Imu, BiasRandomWalkVarianceGrowsLinearlyHeldRate) {
  check_walk_variance(BiasWalkModel::kHeldRate, 100.0);
}

TEST(Imu, AccelerometerAtRestMeasuresMinusGPlusBias) {
  AccelConfig c;
  c.noise_sigma_m_s2.setZero();
  c.bias_walk_sigma.setZero();
  AccelModel acc(c);
  Generator gen = make_generator(3, 1);
  // (5-4) at rest, as the simulator gives it to the accelerometer while the vehicle is held.
  const Vector3d f = quadnav::math::specific_force_at_rest(Eigen::Quaterniond::Identity(), 9.806);
  EXPECT_EQ(f, Vector3d(0.0, 0.0, -9.806));
  const auto m = acc.sample(0, f, gen);
  ASSERT_TRUE(m);
  EXPECT_NEAR((*m - (Vector3d(0, 0, -9.806) + c.initial_bias_m_s2)).norm(), 0.0, 1e-15);
  // Tilted at rest: gravity only, resolved in body axes; the magnitude stays g.
  const Eigen::Quaterniond q = quadnav::math::quat_from_euler(0.3, -0.4, 2.0);
  const Vector3d ft = quadnav::math::specific_force_at_rest(q, 9.806);
  EXPECT_NEAR(ft.norm(), 9.806, 1e-12);
  EXPECT_NEAR(ft.x(), 9.806 * std::sin(-0.4), 1e-12);
}

TEST(Imu, GyroSamplesOnlyAtItsRate) {
  GyroConfig c;
  c.rate_hz = 381.0;
  GyroModel gyro(c);
  Generator gen = make_generator(9, 0);
  int n = 0;
  for (std::uint64_t t = 0; t < 10'000'000; t += 100) n += gyro.sample(t, Vector3d::Zero(), gen) ? 1 : 0;
  EXPECT_EQ(n, 3810);
}

}  // namespace

TEST(Imu, BiasedAxisDrawsOneNormalPerWalkAndPerReading) {
  using quadnav::sensors::BiasedAxis;
  using quadnav::math::standard_normal;
  Generator gen = make_generator(5, 0);
  Generator ref = make_generator(5, 0);
  BiasedAxis axis(0.25, 0.5, 0.0, BiasWalkModel::kRateDensity);
  EXPECT_FALSE(axis.walks());
  axis.walk(0.01, gen);  // sigma 0: the bias stays, but the normal is drawn
  EXPECT_EQ(axis.bias(), 0.25);
  (void)standard_normal(ref);
  EXPECT_EQ(axis.read(1.0, gen), 1.0 + 0.25 + 0.5 * standard_normal(ref));
  EXPECT_EQ(gen, ref);

  BiasedAxis density(0.0, 0.0, 2.0, BiasWalkModel::kRateDensity);
  BiasedAxis held(0.0, 0.0, 2.0, BiasWalkModel::kHeldRate);
  EXPECT_TRUE(density.walks());
  Generator g1 = make_generator(6, 0), g2 = make_generator(6, 0);
  const double n = standard_normal(ref = make_generator(6, 0));
  density.walk(0.04, g1);
  held.walk(0.04, g2);
  EXPECT_DOUBLE_EQ(density.bias(), 2.0 * std::sqrt(0.04) * n);  // (5-3), sigma sqrt(dt) n
  EXPECT_DOUBLE_EQ(held.bias(), 2.0 * 0.04 * n);                // sigma dt n
}

TEST(Imu, TriadIsThreeAxesWalkedThenRead) {
  // The triad's contract: walks x, y, z, then readings x, y, z, from one generator.
  using quadnav::sensors::BiasedAxis;
  using quadnav::sensors::BiasedTriad;
  const Vector3d b0(0.1, -0.2, 0.3), sigma(0.01, 0.02, 0.03), walk(0.5, 0.6, 0.7);
  BiasedTriad triad(100.0, 0, b0, sigma, walk, BiasWalkModel::kHeldRate);
  std::vector<BiasedAxis> axes;
  for (int i = 0; i < 3; ++i) axes.emplace_back(b0(i), sigma(i), walk(i), BiasWalkModel::kHeldRate);
  Generator gt = make_generator(9, 1), ga = make_generator(9, 1);
  const Vector3d truth(1.0, 2.0, 3.0);
  for (std::uint64_t k = 0; k < 5; ++k) {
    const auto m = triad.sample(k * kPeriod100HzUs, truth, gt);
    ASSERT_TRUE(m);
    if (k > 0) {
      for (auto& a : axes) a.walk(static_cast<double>(kPeriod100HzUs) * 1e-6, ga);
    }
    for (int i = 0; i < 3; ++i) EXPECT_EQ((*m)(i), axes[static_cast<std::size_t>(i)].read(truth(i), ga)) << k;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(triad.bias()(i), axes[static_cast<std::size_t>(i)].bias());
  }
  EXPECT_EQ(gt, ga);
}
