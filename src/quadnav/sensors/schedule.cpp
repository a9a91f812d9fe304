#include "quadnav/sensors/schedule.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace quadnav::sensors {
namespace {

__extension__ using Uint128 = unsigned __int128;  // exact k * 1e12 products (GCC, Clang)

constexpr std::uint64_t kMicroHertzPerHertz = 1'000'000;
constexpr Uint128 kUsTimesUhz = static_cast<Uint128>(1'000'000) * 1'000'000;  // 1 s = 1e6 us, 1 Hz = 1e6 uHz

}  // namespace

RateScheduler::RateScheduler(double rate_hz, std::uint64_t phase_us)
    : phase_us_(phase_us), next_due_us_(phase_us) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0 || rate_hz > 1e6) {
    throw std::invalid_argument("sample rate must be finite and in (0, 1e6] Hz, got " +
                                std::to_string(rate_hz));
  }
  rate_uhz_ = static_cast<std::uint64_t>(std::llround(rate_hz * static_cast<double>(kMicroHertzPerHertz)));
  if (rate_uhz_ == 0) {
    throw std::invalid_argument("sample rate below 1 uHz: " + std::to_string(rate_hz));
  }
}

std::uint64_t RateScheduler::due_time_us(std::uint64_t k) const {
  return phase_us_ + static_cast<std::uint64_t>(static_cast<Uint128>(k) * kUsTimesUhz / rate_uhz_);
}

bool RateScheduler::poll(std::uint64_t time_us) {
  if (polled_ && time_us < last_time_us_) {
    throw std::invalid_argument("sensor time went backwards: " + std::to_string(time_us) +
                                " us after " + std::to_string(last_time_us_) + " us");
  }
  polled_ = true;
  last_time_us_ = time_us;
  if (time_us < next_due_us()) return false;
  // Last tick k with t_k <= time_us: floor(k 1e12 / R) <= tau  <=>  k 1e12 <= (tau + 1) R - 1.
  const Uint128 tau = time_us - phase_us_;
  const auto last_due =
      static_cast<std::uint64_t>(((tau + 1) * rate_uhz_ - 1) / kUsTimesUhz);
  missed_ += last_due - next_tick_;
  next_tick_ = last_due + 1;
  next_due_us_ = due_time_us(next_tick_);
  ++taken_;
  return true;
}

}  // namespace quadnav::sensors
