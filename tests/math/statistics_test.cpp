// Chi-square distribution, incomplete gamma, NEES/NIS, RMSE, normal sampler.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <Eigen/LU>

#include "quadnav/math/statistics.hpp"

namespace quadnav::math {
namespace {

TEST(IncompleteGamma, KnownValues) {
  // P(1, x) = 1 - e^-x; P(1/2, x) = erf(sqrt(x)).
  for (double x : {0.01, 0.5, 1.0, 2.0, 5.0, 30.0}) {
    EXPECT_NEAR(regularized_gamma_p(1.0, x), 1.0 - std::exp(-x), 1e-14);
    EXPECT_NEAR(regularized_gamma_p(0.5, x), std::erf(std::sqrt(x)), 1e-14);
    EXPECT_NEAR(regularized_gamma_q(0.5, x), std::erfc(std::sqrt(x)), 1e-14);
  }
  // Both branches (series below a + 1, continued fraction above) agree at the switch.
  EXPECT_NEAR(regularized_gamma_p(10.0, 10.999999), regularized_gamma_p(10.0, 11.000001), 1e-6);
  EXPECT_EQ(regularized_gamma_p(3.0, 0.0), 0.0);
  EXPECT_THROW(regularized_gamma_p(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(regularized_gamma_p(1.0, -1.0), std::invalid_argument);
}

TEST(ChiSquare, QuantilesMatchTables) {
  struct Row {
    double p, dof, x;
  };
  // Standard table values (e.g. NIST/SEMATECH e-Handbook, Abramowitz & Stegun 26.8).
  const Row rows[] = {
      {0.95, 1, 3.841459}, {0.95, 2, 5.991465}, {0.95, 3, 7.814728}, {0.95, 6, 12.591587},
      {0.95, 15, 24.995790}, {0.999, 1, 10.827566}, {0.999, 3, 16.266236}, {0.99, 10, 23.209251},
      {0.975, 10, 20.483177}, {0.025, 10, 3.246973}, {0.05, 100, 77.929465},
      {0.99, 100, 135.806723}, {0.5, 2, 1.386294}, {0.001, 1, 1.570879e-6},
  };
  for (const Row& r : rows) {
    EXPECT_NEAR(chi2_quantile(r.p, r.dof), r.x, 2e-6 * std::max(1.0, r.x)) << r.p << " " << r.dof;
  }
}

TEST(ChiSquare, QuantileInvertsTheCdfForLargeAndFractionalDof) {
  for (double dof : {0.5, 1.0, 4.0, 15.0, 90.0, 750.0, 6000.0}) {
    for (double p : {1e-6, 0.025, 0.5, 0.975, 0.999999}) {
      const double x = chi2_quantile(p, dof);
      EXPECT_NEAR(chi2_cdf(x, dof), p, 1e-10 * std::max(p, 1e-4)) << dof << " " << p;
    }
  }
  // For large dof, the Wilson-Hilferty approximation is close.
  const double dof = 750.0, z = 1.959963984540054;
  const double wh = dof * std::pow(1.0 - 2.0 / (9.0 * dof) + z * std::sqrt(2.0 / (9.0 * dof)), 3);
  EXPECT_NEAR(chi2_quantile(0.975, dof), wh, 0.05);
  EXPECT_THROW(chi2_quantile(1.0, 3.0), std::invalid_argument);
  EXPECT_THROW(chi2_quantile(0.5, 0.0), std::invalid_argument);
}

// The sweep computes gates and bounds in several threads at once: the same values as one thread
// (and, under ThreadSanitizer, no race: std::lgamma's global signgam was one, see log_gamma).
TEST(ChiSquare, ConcurrentCallsGiveTheSingleThreadedValues) {
  std::vector<double> expected;
  for (int dof = 1; dof <= 200; ++dof) expected.push_back(chi2_quantile(0.999, dof) + chi2_cdf(dof * 0.9, dof));
  std::vector<std::vector<double>> got(4);
  std::vector<std::thread> threads;
  for (auto& g : got) {
    threads.emplace_back([&g] {
      for (int dof = 1; dof <= 200; ++dof) g.push_back(chi2_quantile(0.999, dof) + chi2_cdf(dof * 0.9, dof));
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& g : got) EXPECT_EQ(g, expected);
}

TEST(ChiSquare, AverageIntervalAndPdf) {
  const Interval i = chi2_average_interval(0.95, 15, 50);
  EXPECT_NEAR(i.lower, chi2_quantile(0.025, 750) / 50.0, 1e-12);
  EXPECT_LT(i.lower, 15.0);
  EXPECT_GT(i.upper, 15.0);
  EXPECT_TRUE(i.contains(15.0));
  EXPECT_FALSE(i.contains(20.0));
  // pdf of chi2(2) = e^{-x/2} / 2.
  EXPECT_NEAR(chi2_pdf(3.0, 2.0), 0.5 * std::exp(-1.5), 1e-15);
}

TEST(Metrics, RmseNeesNis) {
  const std::vector<double> e = {3.0, -4.0};
  EXPECT_NEAR(rmse(e), std::sqrt(12.5), 1e-15);
  EXPECT_EQ(rmse(std::vector<double>{}), 0.0);
  Eigen::Matrix2d P;
  P << 4.0, 0.0, 0.0, 9.0;
  EXPECT_NEAR(nees(Eigen::Vector2d(2.0, 3.0), P), 2.0, 1e-15);
  Eigen::Matrix2d S;
  S << 2.0, 1.0, 1.0, 2.0;
  const Eigen::Vector2d y(1.0, -1.0);
  EXPECT_NEAR(nis(y, S), y.dot(S.inverse() * y), 1e-14);
}

TEST(NormalSampler, MomentsAndDeterminism) {
  std::mt19937_64 rng(7);
  NormalSampler normal;
  double s = 0.0, s2 = 0.0, s4 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = normal(rng);
    s += v;
    s2 += v * v;
    s4 += v * v * v * v;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(s4 / n, 3.0, 0.06);
  // Same seed, same numbers.
  std::mt19937_64 a(99), b(99);
  NormalSampler na, nb;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(na(a), nb(b));
  EXPECT_GE(uniform01(a), 0.0);
  EXPECT_LT(uniform01(a), 1.0);
}

}  // namespace
}  // namespace quadnav::math
