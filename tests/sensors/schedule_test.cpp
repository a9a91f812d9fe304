// Integer-microsecond scheduling (sensors/schedule.hpp).

#include "quadnav/sensors/schedule.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <gtest/gtest.h>

namespace {

using quadnav::sensors::RateScheduler;

// Samples taken in [0, duration) when poll() is called every step_us.
std::uint64_t count_samples(double rate_hz, std::uint64_t step_us, std::uint64_t duration_us) {
  RateScheduler s(rate_hz);
  std::uint64_t n = 0;
  for (std::uint64_t t = 0; t < duration_us; t += step_us) n += s.poll(t) ? 1 : 0;
  EXPECT_EQ(s.ticks_missed(), 0u);
  EXPECT_EQ(s.samples_taken(), n);
  return n;
}

TEST(Schedule, ExactCountsOverTenSeconds) {
  constexpr std::uint64_t kTenSeconds = 10'000'000;
  // Called every microsecond and at a 1 kHz physics rate: rate * 10 s samples exactly.
  for (std::uint64_t step : {std::uint64_t{1}, std::uint64_t{1000}}) {
    EXPECT_EQ(count_samples(26.0, step, kTenSeconds), 260u) << "step " << step;
    EXPECT_EQ(count_samples(70.0, step, kTenSeconds), 700u) << "step " << step;
    EXPECT_EQ(count_samples(100.0, step, kTenSeconds), 1000u) << "step " << step;
  }
  // A non-integer rate: ticks k = 0..1008 lie before 10 s (1008.065 periods).
  EXPECT_EQ(count_samples(100.8065, 1, kTenSeconds), 1009u);
}

TEST(Schedule, DueTimesDoNotDrift) {
  RateScheduler s(26.0, 500);
  for (std::uint64_t k = 0; k < 100000; k += 997) {
    const double exact_us = 500.0 + static_cast<double>(k) * 1e6 / 26.0;
    EXPECT_EQ(s.due_time_us(k), static_cast<std::uint64_t>(std::floor(exact_us + 1e-6))) << k;
  }
  // After exactly 26 periods, exactly one second has passed (no accumulated rounding).
  EXPECT_EQ(s.due_time_us(26 * 3600), 500u + 3600u * 1'000'000u);
}

TEST(Schedule, SampleAtFirstCallAtOrAfterDueTime) {
  RateScheduler s(70.0);
  // Due at 0, 14285, 28571, 42857, ... us (floor of k * 14285.714).
  EXPECT_TRUE(s.poll(0));
  EXPECT_FALSE(s.poll(14284));
  EXPECT_TRUE(s.poll(14285));
  EXPECT_FALSE(s.poll(14285));  // the same instant again: nothing new is due
  EXPECT_EQ(s.next_due_us(), 28571u);
  EXPECT_TRUE(s.poll(30000));   // late call: sampled then
  EXPECT_EQ(s.next_due_us(), 42857u);  // the schedule keeps its own grid
}

TEST(Schedule, LateCallConsumesOnlyTicksDueByThen) {
  RateScheduler s(100.0);  // due at 0, 10000, 20000, 30000 us
  EXPECT_TRUE(s.poll(0));
  EXPECT_TRUE(s.poll(29999));  // ticks 1 and 2 are due; 3 is not yet
  EXPECT_EQ(s.ticks_missed(), 1u);
  EXPECT_EQ(s.next_due_us(), 30000u);
  EXPECT_TRUE(s.poll(30000));
  EXPECT_FALSE(s.poll(39999));
  EXPECT_TRUE(s.poll(40000));
  EXPECT_EQ(s.samples_taken(), 4u);
}

TEST(Schedule, SlowCallerCountsMissedTicks) {
  RateScheduler s(100.0);
  std::uint64_t n = 0;
  for (std::uint64_t t = 0; t < 10'000'000; t += 100'000) n += s.poll(t) ? 1 : 0;  // 10 Hz calls
  EXPECT_EQ(n, 100u);
  EXPECT_EQ(s.samples_taken() + s.ticks_missed(), 991u);  // ticks 0..990 are due by t = 9.9 s
}

TEST(Schedule, RejectsBadRatesAndBackwardTime) {
  EXPECT_THROW(RateScheduler(0.0), std::invalid_argument);
  EXPECT_THROW(RateScheduler(-1.0), std::invalid_argument);
  EXPECT_THROW(RateScheduler(std::nan("")), std::invalid_argument);
  EXPECT_THROW(RateScheduler(2e6), std::invalid_argument);
  RateScheduler s(10.0);
  s.poll(1000);
  EXPECT_THROW(s.poll(999), std::invalid_argument);
}

}  // namespace
