// The sensor models' seeded streams (sensors/random.hpp) and math's samplers drawn from them.

#include "quadnav/sensors/random.hpp"

#include <cmath>
#include <cstring>
#include <set>

#include <gtest/gtest.h>

namespace {

using quadnav::sensors::Generator;
using quadnav::sensors::make_generator;
using quadnav::math::standard_normal;
using quadnav::math::uniform01;

TEST(Random, StandardNormalMoments) {
  Generator gen = make_generator(42, 0);
  constexpr int kN = 400000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  int beyond_3sigma = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = standard_normal(gen);
    s1 += z;
    s2 += z * z;
    s3 += z * z * z;
    s4 += z * z * z * z;
    if (std::abs(z) > 3.0) ++beyond_3sigma;
  }
  const double n = kN;
  // Standard errors of the sample mean, variance, skewness, kurtosis of N(0,1): 1, sqrt 2,
  // sqrt 6, sqrt 24 over sqrt N; accept 3 of them.
  EXPECT_NEAR(s1 / n, 0.0, 3.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 3.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s3 / n, 0.0, 3.0 * std::sqrt(15.0 / n));  // Var(z^3) = 15
  EXPECT_NEAR(s4 / n, 3.0, 3.0 * std::sqrt(96.0 / n));  // Var(z^4) = 105 - 9
  // Tail mass P(|z| > 3) = 0.0026998 (binomial standard error).
  const double p = 0.0026998;
  EXPECT_NEAR(beyond_3sigma / n, p, 3.0 * std::sqrt(p * (1 - p) / n));
}

TEST(Random, UniformIsInUnitInterval) {
  Generator gen = make_generator(7, 3);
  double sum = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = uniform01(gen);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100000.0, 0.5, 3.0 * std::sqrt(1.0 / 12.0 / 100000.0));
}

TEST(Random, SameSeedSameStreamBitForBit) {
  Generator a = make_generator(123, 4), b = make_generator(123, 4);
  for (int i = 0; i < 1000; ++i) {
    const double x = standard_normal(a), y = standard_normal(b);
    ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0);
  }
}

TEST(Random, StreamsAndSeedsDiffer) {
  // Different stream index or different seed: different, uncorrelated sequences.
  // (123, 5) and (124, 4) would coincide under the naive rule splitmix64(seed + index).
  Generator base = make_generator(123, 4), other_index = make_generator(123, 5),
            other_seed = make_generator(124, 4);
  constexpr int kN = 20000;
  double c1 = 0, c2 = 0;
  int equal = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = standard_normal(base), y = standard_normal(other_index),
                 z = standard_normal(other_seed);
    c1 += x * y;
    c2 += x * z;
    if (x == y || x == z || y == z) ++equal;
  }
  EXPECT_EQ(equal, 0);
  EXPECT_NEAR(c1 / kN, 0.0, 4.0 / std::sqrt(kN));
  EXPECT_NEAR(c2 / kN, 0.0, 4.0 / std::sqrt(kN));
}

TEST(Random, StreamSeedsOfConsecutiveSuiteSeedsNeverCollide) {
  // Monte Carlo runs are seeded 0, 1, 2, ...: no stream of one run may reuse another run's.
  std::set<std::uint64_t> seen;
  for (std::uint64_t seed = 0; seed < 1000; ++seed) {
    for (std::uint64_t index = 0; index < 16; ++index) {
      EXPECT_TRUE(seen.insert(quadnav::sensors::stream_seed(seed, index)).second)
          << "seed " << seed << " stream " << index;
    }
  }
}

}  // namespace
