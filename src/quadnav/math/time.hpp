#pragma once
// Time inside the program is an integer count of microseconds (docs/conventions.md, "Time"):
// multi-rate schedules never drift. Seconds appear only where a formula needs dt and at the edges
// (CSV t_s, config keys in s). These are the only conversions between the two.

#include <cmath>
#include <cstdint>

namespace quadnav::math {

inline constexpr double kMicrosecondsPerSecond = 1e6;

/// Seconds of an integer microsecond count (a time or a duration).
constexpr double to_seconds(std::uint64_t time_us) { return static_cast<double>(time_us) * 1e-6; }
/// The same for a signed count (a difference of times).
constexpr double to_seconds(std::int64_t time_us) { return static_cast<double>(time_us) * 1e-6; }

/// Largest t_s that to_microseconds accepts: t_s 1e6 stays inside llround's range (2^63 us)
/// with room to spare (~285 000 years).
inline constexpr double kMaxTime_s = 9.0e12;

/// The nearest whole microsecond of t_s. Precondition: 0 <= t_s <= kMaxTime_s (readers check it
/// and reject other values as input errors; see records/ and io/).
inline std::uint64_t to_microseconds(double t_s) { return static_cast<std::uint64_t>(std::llround(t_s * 1e6)); }

/// The nearest whole microsecond of a signed t_s (calibration logs may start before 0), for
/// |t_s| <= kMaxTime_s.
inline std::int64_t to_signed_microseconds(double t_s) { return static_cast<std::int64_t>(std::llround(t_s * 1e6)); }

/// A duration in seconds as whole microseconds (rounded); the same precondition.
inline std::uint64_t duration_us(double duration_s) { return to_microseconds(duration_s); }

/// Time in whole microseconds of the k-th tick of a rate f (Hz): t_k = floor(k 1e6 / f), so that
/// a multi-rate schedule never drifts (docs/conventions.md, "Time").
inline std::uint64_t tick_time_us(double rate_hz, std::uint64_t k) {
  return static_cast<std::uint64_t>(std::floor(static_cast<double>(k) * kMicrosecondsPerSecond / rate_hz));
}

}  // namespace quadnav::math
