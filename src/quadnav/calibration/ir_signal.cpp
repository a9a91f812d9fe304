#include "quadnav/calibration/ir_signal.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "quadnav/math/statistics.hpp"
#include "quadnav/math/time.hpp"

namespace quadnav::calibration {

RunningMax::RunningMax(int n) : n_(n) {
  if (n < 1) throw std::invalid_argument("RunningMax: window must be >= 1");
}

std::optional<double> RunningMax::push(double v) {
  // Monotonic deque: O(1) amortised per sample.
  while (!window_.empty() && window_.back().second <= v) window_.pop_back();
  window_.emplace_back(index_, v);
  while (window_.front().first <= index_ - n_) window_.pop_front();
  ++index_;
  if (index_ < n_) return std::nullopt;
  return window_.front().second;
}

void RunningMax::reset() {
  window_.clear();
  index_ = 0;
}

RunningMedian::RunningMedian(int m) : m_(m) {
  if (m < 1) throw std::invalid_argument("RunningMedian: window must be >= 1");
  scratch_.reserve(static_cast<std::size_t>(m));
}

std::optional<double> RunningMedian::push(double v) {
  window_.push_back(v);
  if (window_.size() > static_cast<std::size_t>(m_)) window_.pop_front();
  if (window_.size() < static_cast<std::size_t>(m_)) return std::nullopt;
  scratch_.assign(window_.begin(), window_.end());
  const std::size_t mid = scratch_.size() / 2;
  std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid), scratch_.end());
  const double upper = scratch_[mid];
  if (scratch_.size() % 2 == 1) return upper;
  const double lower = *std::max_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

void RunningMedian::reset() { window_.clear(); }

IrPreprocessor::IrPreprocessor(int max_window, int median_window) : max_(max_window), median_(median_window) {}

std::optional<double> IrPreprocessor::push(double counts) {
  const std::optional<double> m = max_.push(counts);  // 9-1-4: interference
  if (!m) return std::nullopt;
  return median_.push(*m);  // 9-1-4: spikes
}

void IrPreprocessor::reset() {
  max_.reset();
  median_.reset();
}

IrRawSimulator::IrRawSimulator(const IrCurve& curve, const IrInterferenceConfig& config)
    : curve_(curve), config_(config) {
  if (!(config.update_rate_hz > 0.0)) throw std::invalid_argument("IrRawSimulator: update rate must be > 0");
  if (!(config.factor_min > 0.0 && config.factor_max >= config.factor_min)) {
    throw std::invalid_argument("IrRawSimulator: need 0 < factor_min <= factor_max");
  }
}

std::int64_t IrRawSimulator::update_time_us(std::int64_t k) const {
  return config_.phase_us + static_cast<std::int64_t>(math::tick_time_us(config_.update_rate_hz, static_cast<std::uint64_t>(k)));
}

IrRawSimulator::Output IrRawSimulator::sample(std::int64_t time_us, double true_distance_m, Generator& gen) {
  auto update = [&]() {
    const double noisy_m = true_distance_m + config_.range_noise_sigma_m * math::standard_normal(gen);
    const double u_corrupt = math::uniform01(gen);
    const double u_factor = math::uniform01(gen);
    const double p = held_interfered_ ? config_.p_continue : config_.p_start;
    held_interfered_ = have_update_ && u_corrupt < p;
    const double denom = std::max(noisy_m - curve_.b_m, 1e-6);
    double c = curve_.a_count_m / denom;  // inverse of (9-1)
    if (held_interfered_) c *= config_.factor_min + (config_.factor_max - config_.factor_min) * u_factor;
    held_counts_ = c;
    have_update_ = true;
  };
  while (update_time_us(next_update_index_) <= time_us) {
    update();
    ++next_update_index_;
  }
  if (!have_update_) update();  // before the first scheduled update: the power-on reading
  const double read = held_counts_ + config_.adc_noise_sigma_counts * math::standard_normal(gen);
  Output out;
  out.interfered = held_interfered_;
  const double r = std::nearbyint(read);
  if (r < 0.0) {
    out.counts = {0, true};
  } else if (r > static_cast<double>(kAdcMaxCount)) {
    out.counts = {kAdcMaxCount, true};
  } else {
    out.counts = {static_cast<std::int32_t>(r), false};
  }
  return out;
}

}  // namespace quadnav::calibration
