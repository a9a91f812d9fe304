#pragma once
// Integer-microsecond sample schedule of one sensor. The k-th sample is due at
//   t_k = phase_us + floor(k * 1e6 / rate_hz)   [us]   (docs/conventions.md),
// computed from k (never by accumulating a rounded period), so a 26 Hz or 70 Hz sensor never
// drifts against a 1 kHz loop: after 10 s a 26 Hz sensor has sampled exactly 260 times.
// The rate is held as an integer number of micro-hertz (100.8065 Hz is exact).

#include <cstdint>

namespace quadnav::sensors {

class RateScheduler {
 public:
  /// Throws std::invalid_argument unless 0 < rate_hz <= 1e6 and finite.
  explicit RateScheduler(double rate_hz, std::uint64_t phase_us = 0);

  /// True if a sample is due at time_us, i.e. time_us >= the next due time; consumes every tick
  /// due up to time_us (all but one of them count as missed: the caller stepped slower than the
  /// sensor). time_us must not decrease between calls (std::invalid_argument otherwise).
  bool poll(std::uint64_t time_us);

  /// Due time of tick k.
  std::uint64_t due_time_us(std::uint64_t k) const;
  std::uint64_t next_due_us() const { return next_due_us_; }
  std::uint64_t samples_taken() const { return taken_; }
  std::uint64_t ticks_missed() const { return missed_; }
  double rate_hz() const { return static_cast<double>(rate_uhz_) * 1e-6; }

 private:
  std::uint64_t rate_uhz_;
  std::uint64_t phase_us_;
  std::uint64_t next_tick_{0};
  std::uint64_t next_due_us_;  // due_time_us(next_tick_), cached: poll() is called every step
  std::uint64_t taken_{0};
  std::uint64_t missed_{0};
  std::uint64_t last_time_us_{0};
  bool polled_{false};
};

}  // namespace quadnav::sensors
