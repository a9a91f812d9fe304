#pragma once
// Gyroscope (5-2, 5-3) and accelerometer (5-4, 5-5) models: measurement = truth + bias + white
// noise, bias a random walk, each axis with its own parameters (App. A-2).

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadnav/sensors/random.hpp"
#include "quadnav/sensors/schedule.hpp"

namespace quadnav::sensors {

/// How the App. A-2 random-walk sigma is turned into a per-sample step (docs/sensors.md).
enum class BiasWalkModel {
  /// sigma is a rate density [unit/s/sqrt(s)]: bias += sigma sqrt(dt) n. Var grows as sigma^2 t.
  kRateDensity,
  /// sigma is the std of the bias derivative held over each sample [unit/s], as the thesis's
  /// (6-13) W = (int A dt) G with Q = sigma^2 implies: bias += sigma dt n. Var grows as sigma^2 dt t.
  kHeldRate,
};

// One bit of the ADC in SI units (App. C calibration factors); App. A-2 sets the bias to 1 bit
// and the random-walk sigma to 10 bits.
inline constexpr double kGyroBitX_rad_s = 720.0 / 457.0 * std::numbers::pi / 180.0;  // App. A-2, C
inline constexpr double kGyroBitY_rad_s = 720.0 / 437.0 * std::numbers::pi / 180.0;  // App. A-2, C
inline constexpr double kGyroBitZ_rad_s = 720.0 / 696.0 * std::numbers::pi / 180.0;  // App. A-2, C
inline constexpr double kAccBit_m_s2 = 9.81 / 100.0;  // App. A-2 (App. C: 9.8065/100)

struct GyroConfig {
  bool enabled{true};
  double rate_hz{100.0};      // App. A-1 sampling period dt = 0.01 s (the ADC filter ran at 381 Hz)
  std::uint64_t phase_us{0};  // time of the first sample
  Eigen::Vector3d initial_bias_rad_s{kGyroBitX_rad_s, kGyroBitY_rad_s, kGyroBitZ_rad_s};
  Eigen::Vector3d noise_sigma_rad_s{0.0687, 0.0486, 0.0515};
  // A-2 "random walk bias" (10 bits): rad/s/sqrt(s) for kRateDensity, rad/s^2 for kHeldRate.
  Eigen::Vector3d bias_walk_sigma{10.0 * kGyroBitX_rad_s, 10.0 * kGyroBitY_rad_s,
                                  10.0 * kGyroBitZ_rad_s};
  BiasWalkModel walk_model{BiasWalkModel::kHeldRate};  // as the thesis's filter Q (App. F, H) implies
};

struct AccelConfig {
  bool enabled{true};
  double rate_hz{100.0};      // App. A-1 dt = 0.01 s
  std::uint64_t phase_us{0};
  Eigen::Vector3d initial_bias_m_s2{kAccBit_m_s2, kAccBit_m_s2, kAccBit_m_s2};  // 9.81/100
  Eigen::Vector3d noise_sigma_m_s2{1.5247, 1.5376, 1.0};
  // A-2 (printed under a second "Gyroscope random walk bias [rad/s^2]" heading): 9.81/10;
  // m/s^2/sqrt(s) for kRateDensity, m/s^3 for kHeldRate.
  Eigen::Vector3d bias_walk_sigma{9.81 / 10.0, 9.81 / 10.0, 9.81 / 10.0};
  BiasWalkModel walk_model{BiasWalkModel::kHeldRate};  // as the thesis's filter Q (App. F, H) implies
};

/// One axis of a biased sensor: a reading is truth + bias + white noise (5-2, 5-5), the bias a
/// random walk (5-3). BiasedTriad is three of them on one schedule; the ADC front end of the
/// onboard flight (hil::OnboardFlight) reads each axis at its own microsecond (Table 8-1).
class BiasedAxis {
 public:
  BiasedAxis(double initial_bias, double noise_sigma, double bias_walk_sigma, BiasWalkModel walk_model);

  /// (5-3): the bias walks over dt_s, by sigma sqrt(dt) n (kRateDensity) or sigma dt n
  /// (kHeldRate). Draws one normal, also when bias_walk_sigma is 0.
  void walk(double dt_s, Generator& gen);
  /// (5-2), (5-5): truth + bias + noise_sigma n. Draws one normal.
  double read(double truth, Generator& gen) const;

  double bias() const { return bias_; }
  /// Whether walk() can move the bias (bias_walk_sigma > 0).
  bool walks() const { return bias_walk_sigma_ > 0.0; }

 private:
  double bias_;
  double noise_sigma_;
  double bias_walk_sigma_;
  BiasWalkModel walk_model_;
};

/// A three-axis sensor with a random-walk bias and white noise, sampled on its own schedule.
class BiasedTriad {
 public:
  BiasedTriad(double rate_hz, std::uint64_t phase_us, const Eigen::Vector3d& initial_bias,
              const Eigen::Vector3d& noise_sigma, const Eigen::Vector3d& bias_walk_sigma,
              BiasWalkModel walk_model);

  /// If a sample is due at time_us: advance the bias over the time since the last sample, then
  /// return truth + bias + noise. Each sample draws 3 (first sample) or 6 normals, in a fixed
  /// order (walk x, y, z, then noise x, y, z), whatever the truth.
  std::optional<Eigen::Vector3d> sample(std::uint64_t time_us, const Eigen::Vector3d& truth,
                                        Generator& gen);

  /// The bias of the latest sample (the initial bias before the first).
  Eigen::Vector3d bias() const { return {axes_[0].bias(), axes_[1].bias(), axes_[2].bias()}; }
  const RateScheduler& schedule() const { return schedule_; }

 private:
  RateScheduler schedule_;
  std::array<BiasedAxis, 3> axes_;
  std::optional<std::uint64_t> last_sample_us_;
};

/// Rate gyro (5-2), (5-3): measures rate_body_rad_s.
class GyroModel {
 public:
  explicit GyroModel(const GyroConfig& config);
  std::optional<Eigen::Vector3d> sample(std::uint64_t time_us,
                                        const Eigen::Vector3d& rate_body_rad_s, Generator& gen) {
    return triad_.sample(time_us, rate_body_rad_s, gen);
  }
  Eigen::Vector3d bias_rad_s() const { return triad_.bias(); }
  const RateScheduler& schedule() const { return triad_.schedule(); }

 private:
  BiasedTriad triad_;
};

/// Accelerometer (5-5): measures the specific force (5-4) in body axes.
class AccelModel {
 public:
  explicit AccelModel(const AccelConfig& config);
  std::optional<Eigen::Vector3d> sample(std::uint64_t time_us,
                                        const Eigen::Vector3d& specific_force_body_m_s2,
                                        Generator& gen) {
    return triad_.sample(time_us, specific_force_body_m_s2, gen);
  }
  Eigen::Vector3d bias_m_s2() const { return triad_.bias(); }
  const RateScheduler& schedule() const { return triad_.schedule(); }

 private:
  BiasedTriad triad_;
};

inline constexpr double kGravity_m_s2 = 9.806;  // App. A-1

}  // namespace quadnav::sensors
