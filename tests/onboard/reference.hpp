// Host-only helpers of the onboard tests: the floating-point
// reference of the attitude filter (the same equations (8-3)..(8-5) in double, with the
// thesis's exact gains), and a generator of synthetic flights in ADC counts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "quadnav/onboard/flight_slot.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/onboard/host_scaling.hpp"

namespace quadnav::onboard::test {

constexpr double kPi = host::kPi;
constexpr double kDegPerRad = 180.0 / kPi;

// The project's seeded uniform and Marsaglia-polar normal (same seed, same numbers on every
// standard library).
using math::NormalSampler;
using math::uniform01;

// (8-3)..(8-5) in double: dt = 1, angle units, the thesis gains -1/400 and 1/4e6, the same
// clamps as the fixed-point filter.
struct FloatAxisParams {
  double measurement_gain{0.0};  // C, angle units per count
  double k_angle{-1.0 / 400.0};
  double k_bias{1.0 / 4.0e6};
  double angle_limit{0.0};       // angle units
  double bias_limit{1023.0};     // counts
};
struct FloatAxisState {
  double angle{0.0};
  double bias{0.0};
};
inline FloatAxisParams float_params_like(const AttitudeAxisParams& p, double measurement_gain) {
  FloatAxisParams f;
  f.measurement_gain = measurement_gain;
  f.angle_limit = p.angle_limit;
  f.bias_limit = p.bias_limit;
  return f;
}
inline void float_axis_step(const FloatAxisParams& p, FloatAxisState& s, double rate_counts,
                            double acc_counts) {
  const double pred = std::clamp(s.angle + rate_counts - s.bias, -p.angle_limit, p.angle_limit);
  const double meas = std::clamp(p.measurement_gain * std::clamp(acc_counts, -1023.0, 1023.0),
                                 -p.angle_limit, p.angle_limit);
  const double e = pred - meas;
  s.angle = std::clamp(pred + p.k_angle * e, -p.angle_limit, p.angle_limit);
  s.bias = std::clamp(s.bias + p.k_bias * e, -p.bias_limit, p.bias_limit);
}

// One filter step of a synthetic flight: the truth and what the ADC and magnetometer read.
struct FlightSample {
  double roll_rad{0.0};
  double pitch_rad{0.0};
  double yaw_rad{0.0};
  SlotInput input;
};

struct FlightSpec {
  double duration_s{120.0};
  double max_angle_rad{15.0 * kPi / 180.0};   // amplitude of the sum of sines per axis
  double gyro_bias_x_counts{4.0};             // true bias, counts
  double gyro_bias_y_counts{-6.0};
  double gyro_noise_x_rad_s{0.0687};          // App. A-2
  double gyro_noise_y_rad_s{0.0486};
  double gyro_noise_z_rad_s{0.0515};
  double acc_noise_m_s2{1.5};                 // App. A-2: 1.52, 1.54
  double mag_norm_counts{2000.0};
  double mag_inclination_rad{60.0 * kPi / 180.0};  // field dip below the horizon
  double mag_noise_counts{5.0};
  double yaw_rate_rad_s{0.2};                 // slow constant turn
  double min_frequency_hz{0.05};              // of the roll and pitch sines
  double max_frequency_hz{0.8};
};

// Smooth roll/pitch (sums of three sines with random frequencies and phases),
// body rates from the Euler-rate kinematics (3-2) inverted, gyro = rate + bias + noise,
// accelerometer = (8-1) gravity components + noise, magnetometer = rotated field + noise, all in
// counts with the App. C factors and the 10-bit clip.
inline std::vector<FlightSample> make_flight(const FlightSpec& spec, const SensorZero& zero,
                                             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  NormalSampler normal;
  const host::AppCScale sc;
  const double dt = sc.filter_dt_s;
  struct Sine {
    double a, w, ph;
  };
  auto make_axis = [&]() {
    std::vector<Sine> s;
    for (int i = 0; i < 3; ++i) {
      const double f =
          spec.min_frequency_hz + (spec.max_frequency_hz - spec.min_frequency_hz) * uniform01(rng);
      s.push_back({spec.max_angle_rad / 3.0, 2.0 * kPi * f, 2.0 * kPi * uniform01(rng)});
    }
    return s;
  };
  const auto roll_s = make_axis();
  const auto pitch_s = make_axis();
  auto eval = [](const std::vector<Sine>& s, double t, double& v, double& d) {
    v = 0.0;
    d = 0.0;
    for (const Sine& x : s) {
      v += x.a * std::sin(x.w * t + x.ph);
      d += x.a * x.w * std::cos(x.w * t + x.ph);
    }
  };
  const auto n = static_cast<std::size_t>(spec.duration_s / dt);
  std::vector<FlightSample> out;
  out.reserve(n);
  const double g = sc.gravity_m_s2;
  const double mn = spec.mag_norm_counts * std::cos(spec.mag_inclination_rad);
  const double md = spec.mag_norm_counts * std::sin(spec.mag_inclination_rad);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    FlightSample fs;
    double phi = 0.0, phid = 0.0, th = 0.0, thd = 0.0;
    eval(roll_s, t, phi, phid);
    eval(pitch_s, t, th, thd);
    const double psi = std::remainder(spec.yaw_rate_rad_s * t, 2.0 * kPi);
    const double psid = spec.yaw_rate_rad_s;
    fs.roll_rad = phi;
    fs.pitch_rad = th;
    fs.yaw_rad = psi;
    // Body rates from Euler rates, inverse of (3-2).
    const Eigen::Vector3d rate = math::body_rate_matrix(phi, th) * Eigen::Vector3d(phid, thd, psid);
    const double p = rate(0), q = rate(1), r = rate(2);
    SlotInput& in = fs.input;
    in.gyro_x = host::si_to_adc_counts(
        p + spec.gyro_bias_x_counts * sc.gyro_x_rad_s_per_count + spec.gyro_noise_x_rad_s * normal(rng),
        sc.gyro_x_rad_s_per_count, zero.gyro_x);
    in.gyro_y = host::si_to_adc_counts(
        q + spec.gyro_bias_y_counts * sc.gyro_y_rad_s_per_count + spec.gyro_noise_y_rad_s * normal(rng),
        sc.gyro_y_rad_s_per_count, zero.gyro_y);
    in.gyro_z = host::si_to_adc_counts(r + spec.gyro_noise_z_rad_s * normal(rng),
                                       sc.gyro_z_rad_s_per_count, zero.gyro_z);
    // (8-1) specific force at rest.
    const Eigen::Vector3d f = math::specific_force_at_rest(phi, th, g);
    in.acc_x = host::si_to_adc_counts(f(0) + spec.acc_noise_m_s2 * normal(rng),
                                      sc.acc_m_s2_per_count, zero.acc_x);
    in.acc_y = host::si_to_adc_counts(f(1) + spec.acc_noise_m_s2 * normal(rng),
                                      sc.acc_m_s2_per_count, zero.acc_y);
    // Field (north, 0, down) in NED rotated into the body: m_b = R(phi,theta,psi)^T m_ned (5-6).
    const Eigen::Vector3d m_body =
        math::dcm_from_euler(phi, th, psi).transpose() * Eigen::Vector3d(mn, 0.0, md);
    const double a0 = m_body(0), b1 = m_body(1), b2 = m_body(2);
    auto mag = [&](double v) {
      return static_cast<std::int16_t>(std::lround(v + spec.mag_noise_counts * normal(rng)));
    };
    in.mag_x = mag(a0);
    in.mag_y = mag(b1);
    in.mag_z = mag(b2);
    out.push_back(fs);
  }
  return out;
}

}  // namespace quadnav::onboard::test
