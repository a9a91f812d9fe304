#pragma once
// The IR signal on the downlink and its preprocessing (5-4-1, 9-1-4).
//
// What the ground receives from one Sharp sensor: the sensor refreshes its output at its own
// rate (GP2Y0A02YK ~26 Hz, GP2Y0A700K0F ~70 Hz, 5-4-1) and holds it; the ADC reads the held
// voltage and the downlink sends the latest count at 100.8065 Hz, so each update shows up in
// one to four consecutive samples. "The IR sensors also measure the reflection of the beams on
// opposite walls of the other IR sensors" (5-4-1): an update that caught another sensor's spot
// reads a wrong, LONGER range (a LOWER count: the thesis removes them with a running MAXIMUM of
// the counts, 9-1-4), held for the whole update period.
//
// Preprocessing (9-1-4): maximum of the last n counts (removes interference shorter than n
// samples), then the median of the last m maxima (removes what is left: bursts longer than the
// max window, the update-rate steps), then (9-1).

#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "quadnav/calibration/adc.hpp"

namespace quadnav::calibration {

// ---------------------------------------------------------------------------------------------
// Seeded randomness: the generator type of the IR streams; the samplers are math's
// (math::uniform01, math::standard_normal in math/statistics.hpp, bit-exact across standard
// libraries).

using Generator = std::mt19937_64;

// ---------------------------------------------------------------------------------------------
// Preprocessing.

/// Maximum of the last n values (n >= 1). Returns a value once n values have been pushed.
class RunningMax {
 public:
  explicit RunningMax(int n);
  std::optional<double> push(double v);
  void reset();

 private:
  int n_;
  std::int64_t index_{0};
  std::deque<std::pair<std::int64_t, double>> window_;  // decreasing values, with their index
};

/// Median of the last m values (m >= 1; the mean of the two middle values for even m).
/// Returns a value once m values have been pushed.
class RunningMedian {
 public:
  explicit RunningMedian(int m);
  std::optional<double> push(double v);
  void reset();

 private:
  int m_;
  std::deque<double> window_;
  std::vector<double> scratch_;
};

/// Max over n then median over m of one channel's counts (9-1-4).
class IrPreprocessor {
 public:
  IrPreprocessor(int max_window, int median_window);
  /// The preprocessed count, once both windows are full.
  std::optional<double> push(double counts);
  void reset();

 private:
  RunningMax max_;
  RunningMedian median_;
};

// ---------------------------------------------------------------------------------------------
// The raw count stream of one sensor, with interference (for the simulator and the tests).

struct IrInterferenceConfig {
  double update_rate_hz{70.0};       // the sensor's own refresh rate (5-4-1)
  std::int64_t phase_us{0};          // time of its first update
  double range_noise_sigma_m{0.02};  // noise of one update, in range
  double adc_noise_sigma_counts{0.5};  // noise of one ADC reading of the held output
  // Interference: an update is corrupted with probability p_start after a clean one and
  // p_continue after a corrupted one (p_continue > p_start: bursts while another beam's spot
  // stays in view; equal: independent updates, the default).
  double p_start{0.1};
  double p_continue{0.1};
  // A corrupted update reads count * f, f uniform in [factor_min, factor_max] (a longer range).
  double factor_min{0.2};
  double factor_max{0.8};
};

class IrRawSimulator {
 public:
  IrRawSimulator(const IrCurve& curve, const IrInterferenceConfig& config);

  struct Output {
    Counts counts;
    bool interfered{false};  // the held update is a corrupted one
  };

  /// The count the downlink sends at time_us (call with non-decreasing times). Every sensor
  /// update since the previous call draws one normal and two uniforms, and every call one more
  /// normal, whatever the values: the k-th update's noise does not depend on the path.
  Output sample(std::int64_t time_us, double true_distance_m, Generator& gen);

 private:
  IrCurve curve_;
  IrInterferenceConfig config_;
  std::int64_t next_update_index_{0};
  double held_counts_{0.0};
  bool held_interfered_{false};
  bool have_update_{false};
  std::int64_t update_time_us(std::int64_t k) const;
};

}  // namespace quadnav::calibration
