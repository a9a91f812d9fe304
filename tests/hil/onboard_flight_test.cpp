// The vehicle flown by the onboard fixed-point filter and controller (issue 4, item 2; thesis
// 8-5): hover with rate + angle feedback, a hit on a motor hub recovered, the drift of rate-only
// feedback, determinism, and the wiring of every simulated ADC channel. (The hub hit's r x F is
// tested with the disturbance type, tests/sim/disturbance_test.cpp.)

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"
#include "quadnav/onboard/controller.hpp"
#include "quadnav/hil/onboard_flight.hpp"
#include "quadnav/vehicle/dynamics.hpp"

namespace quadnav::hil {
namespace {

using math::rad_to_deg;
using onboard::ControlMode;
using sim::hub_hit;
using sim::torque_pulse;

constexpr std::uint64_t kHitUs = 5'000'000;        // the hit, 5 s into the flight
constexpr std::uint64_t kHitDurationUs = 20'000;   // 20 ms
constexpr double kHitTorqueNm = 2.0;               // sized for a tilt > 10 deg (docs/onboard.md)

double tilt_deg(const OnboardSlotRecord& r) {
  return rad_to_deg(std::max(std::abs(r.truth_euler_rad(0)), std::abs(r.truth_euler_rad(1))));
}

std::vector<OnboardSlotRecord> fly(const OnboardFlightConfig& config, AdcClipCounts* clips = nullptr) {
  OnboardFlight flight(config);
  std::vector<OnboardSlotRecord> slots;
  OnboardObservers obs;
  obs.slot = [&](const OnboardSlotRecord& r) { slots.push_back(r); };
  flight.run(obs);
  if (clips != nullptr) *clips = flight.adc_clips();
  return slots;
}

OnboardFlightConfig noise_free() {
  OnboardFlightConfig c;
  c.errors.gyro_noise_sigma_rad_s.setZero();
  c.errors.gyro_bias_rad_s.setZero();
  c.errors.acc_noise_sigma_m_s2.setZero();
  c.errors.acc_bias_m_s2.setZero();
  c.errors.mag_noise_sigma.setZero();
  c.errors.ir_noise_sigma_m = 0.0;
  return c;
}

// A hit on the hub of motor 2 (right): a downward force whose moment about the CoG is
// kHitTorqueNm of positive roll.
OnboardFlightConfig with_hit(OnboardFlightConfig c) {
  c.duration_us = kHitUs + 3'000'000;
  const double force_N = kHitTorqueNm / c.vehicle.arm_length_m;
  c.disturbances.push_back(hub_hit(c.vehicle, 1, Eigen::Vector3d(0.0, 0.0, force_N), kHitUs, kHitDurationUs));
  return c;
}

struct HitMetrics {
  double pre_max_tilt_deg{0.0};
  double peak_roll_deg{0.0};
  double peak_tilt_deg{0.0};
  double recovery_s{0.0};  // last time after the hit with tilt > 3 deg
  double min_tilt_2_to_3_s_deg{1e9};
  double max_tilt_2_to_3_s_deg{0.0};
};

HitMetrics hit_metrics(const std::vector<OnboardSlotRecord>& slots) {
  HitMetrics m;
  for (const OnboardSlotRecord& r : slots) {
    const double tilt = tilt_deg(r);
    if (r.time_us < kHitUs) {
      m.pre_max_tilt_deg = std::max(m.pre_max_tilt_deg, tilt);
      continue;
    }
    const double after_s = static_cast<double>(r.time_us - kHitUs) * 1e-6;
    m.peak_roll_deg = std::max(m.peak_roll_deg, rad_to_deg(r.truth_euler_rad(0)));
    m.peak_tilt_deg = std::max(m.peak_tilt_deg, tilt);
    if (tilt > 3.0) m.recovery_s = after_s;
    if (after_s >= 2.0 && after_s <= 3.0) {
      m.min_tilt_2_to_3_s_deg = std::min(m.min_tilt_2_to_3_s_deg, tilt);
      m.max_tilt_2_to_3_s_deg = std::max(m.max_tilt_2_to_3_s_deg, tilt);
    }
  }
  return m;
}

TEST(OnboardFlight, NoiseFreeHoverIsExactlyLevelAtTheHoverPwm) {
  OnboardFlightConfig c = noise_free();
  c.duration_us = 3'000'000;
  const auto slots = fly(c);
  ASSERT_GT(slots.size(), 1000u);
  const double pwm = hover_pwm(c);
  const auto expected = static_cast<std::uint16_t>(std::lround(pwm));
  EXPECT_NEAR(pwm, 110.45, 0.5);  // 4.87 V of 11.1 V at 8-bit PWM
  for (const OnboardSlotRecord& r : slots) {
    EXPECT_LT(tilt_deg(r), 1e-9);
    if (r.time_us < c.release_us) continue;  // held; no RC frame before 20 ms
    EXPECT_EQ(r.output.estimate.roll_units, 0);
    EXPECT_EQ(r.output.estimate.pitch_units, 0);
    for (int i = 0; i < 4; ++i) ASSERT_EQ(r.output.control.motor_pwm[i], expected) << "t_us " << r.time_us;
  }
  // The rounded throttle leaves < 0.5 PWM of thrust error: a slow vertical drift only.
  EXPECT_LT(std::abs(slots.back().truth.position_ned_m.z() - c.initial.position_ned_m.z()), 0.1);
}

TEST(OnboardFlight, HoverThrottleGivesTheNearestPwm) {
  OnboardFlightConfig c;
  const std::uint16_t ticks = hover_throttle_ticks(c);
  const auto& ctl = c.onboard.control;
  const std::int32_t u = onboard::controller_term<std::int32_t>(
      ctl.gains.rc_throttle_q8, static_cast<std::int16_t>(ticks - ctl.rc_throttle_min_ticks));
  EXPECT_LE(std::abs(static_cast<double>(u) - hover_pwm(c)), 0.5);
  // The complete model's blade-element thrust at Omega_H exceeds b Omega_H^2 (1.5 %), so it
  // hovers a little below Omega_H; the simplified model hovers at Omega_H exactly.
  EXPECT_LT(hover_rotor_speed_rad_s(c.vehicle), c.vehicle.hover_rotor_speed_rad_s());
  vehicle::VehicleParams simple = c.vehicle;
  simple.fidelity = vehicle::ModelFidelity::kSimplified;
  EXPECT_DOUBLE_EQ(hover_rotor_speed_rad_s(simple), simple.hover_rotor_speed_rad_s());
  // A battery too weak for hover is an input error.
  c.battery_V = 3.0;
  EXPECT_THROW((void)hover_throttle_ticks(c), std::invalid_argument);
}

TEST(OnboardFlight, HoverHeldWithRateAndAngleFeedback) {
  OnboardFlightConfig c;  // A-2 noise and biases, static zero, sticks centred, 20 s
  ASSERT_EQ(c.onboard.control.mode, ControlMode::rate_and_angle);
  AdcClipCounts clips;
  const auto slots = fly(c, &clips);
  double max_tilt = 0.0, sum_tilt2 = 0.0, sum_err2 = 0.0, max_yaw = 0.0;
  for (const OnboardSlotRecord& r : slots) {
    const double t = tilt_deg(r);
    max_tilt = std::max(max_tilt, t);
    sum_tilt2 += t * t;
    for (int k = 0; k < 2; ++k) {
      const double e = rad_to_deg(r.filter_euler_rad(k) - r.truth_euler_rad(k));
      sum_err2 += e * e;
    }
    max_yaw = std::max(max_yaw, std::abs(rad_to_deg(r.truth_euler_rad(2))));
  }
  const double n = static_cast<double>(slots.size());
  const double rms_tilt = std::sqrt(sum_tilt2 / n);
  const double filter_rms = std::sqrt(sum_err2 / (2.0 * n));
  RecordProperty("max_tilt_deg", std::to_string(max_tilt));
  RecordProperty("filter_rms_deg", std::to_string(filter_rms));
  std::printf("hover 20 s: max tilt %.2f deg, rms tilt %.2f deg, filter-truth rms %.2f deg, max |psi| %.2f deg\n",
              max_tilt, rms_tilt, filter_rms, max_yaw);
  EXPECT_EQ(slots.size(), 7631u);  // 20 s at 381.56 Hz
  EXPECT_LT(max_tilt, 3.0);
  EXPECT_LT(rms_tilt, 1.5);
  EXPECT_LT(filter_rms, 1.5);  // the onboard angles track the truth
  EXPECT_LT(max_yaw, 10.0);    // magnetic heading hold (P_psi)
  EXPECT_EQ(clips.gyro, 0u);
  EXPECT_EQ(clips.acc, 0u);
}

TEST(OnboardFlight, HitOnAMotorHubIsRecoveredWithin2sWithAngleFeedback) {
  const auto slots = fly(with_hit(OnboardFlightConfig{}));
  const HitMetrics m = hit_metrics(slots);
  std::printf("hit, rate + angle: pre-hit max %.2f deg, peak roll %.2f deg, back below 3 deg after %.3f s, "
              "tilt at +2..3 s in [%.2f, %.2f] deg\n",
              m.pre_max_tilt_deg, m.peak_roll_deg, m.recovery_s, m.min_tilt_2_to_3_s_deg,
              m.max_tilt_2_to_3_s_deg);
  RecordProperty("peak_roll_deg", std::to_string(m.peak_roll_deg));
  RecordProperty("recovery_s", std::to_string(m.recovery_s));
  EXPECT_LT(m.pre_max_tilt_deg, 3.0);
  EXPECT_GT(m.peak_roll_deg, 10.0);  // the hit rolls the vehicle right (positive roll)
  EXPECT_LT(m.peak_tilt_deg, 20.0);
  EXPECT_LT(m.recovery_s, 2.0);
  EXPECT_LT(m.max_tilt_2_to_3_s_deg, 3.0);
}

TEST(OnboardFlight, RateFeedbackAloneDoesNotRecoverTheAttitude) {
  OnboardFlightConfig c;
  c.onboard.control.mode = ControlMode::rate_only;
  const HitMetrics m = hit_metrics(fly(with_hit(c)));
  std::printf("hit, rate only: peak roll %.2f deg, tilt at +2..3 s in [%.2f, %.2f] deg\n", m.peak_roll_deg,
              m.min_tilt_2_to_3_s_deg, m.max_tilt_2_to_3_s_deg);
  EXPECT_GT(m.peak_roll_deg, 10.0);
  // The rate loop stops the rotation but nothing brings the angle back (8-5, figure 8-3).
  EXPECT_GT(m.min_tilt_2_to_3_s_deg, 5.0);
}

TEST(OnboardFlight, RateFeedbackAloneDriftsOnAGyroBiasThatAngleFeedbackHolds) {
  // No static zero: the A-2 1-bit gyro and accelerometer biases are left to the filter.
  OnboardFlightConfig c;
  c.static_zero_samples = 0;
  c.onboard.control.mode = ControlMode::rate_only;
  const auto rate_only = fly(c);
  double t_10deg_s = -1.0;
  double tilt_5s = 0.0;
  for (const OnboardSlotRecord& r : rate_only) {
    if (r.time_us <= 5'000'000) tilt_5s = tilt_deg(r);
    if (t_10deg_s < 0.0 && tilt_deg(r) > 10.0) t_10deg_s = static_cast<double>(r.time_us) * 1e-6;
  }
  const double final_rate_only = tilt_deg(rate_only.back());

  c.onboard.control.mode = ControlMode::rate_and_angle;
  const auto with_angle = fly(c);
  double max_with_angle = 0.0;
  for (const OnboardSlotRecord& r : with_angle) max_with_angle = std::max(max_with_angle, tilt_deg(r));
  const Eigen::Vector2d bias_counts(
      with_angle.back().filter_bias_rad_s(0) / c.scale.gyro_x_rad_s_per_count,
      with_angle.back().filter_bias_rad_s(1) / c.scale.gyro_y_rad_s_per_count);
  std::printf("uncalibrated 1-bit bias: rate only tilts %.2f deg at 5 s (%.2f deg/s), > 10 deg at %.2f s, %.2f deg "
              "at 20 s; rate + angle max %.2f deg; bias states %.2f %.2f counts (truth 1)\n",
              tilt_5s, tilt_5s / 5.0, t_10deg_s, final_rate_only, max_with_angle, bias_counts(0), bias_counts(1));
  EXPECT_GT(t_10deg_s, 0.0);
  EXPECT_LT(t_10deg_s, 15.0);
  EXPECT_GT(final_rate_only, 10.0);
  EXPECT_LT(max_with_angle, 10.0);
  // The bias states learn the uncalibrated bias with the 26-s time constant of K2/|K1|.
  EXPECT_GT(bias_counts.minCoeff(), 0.3);
  EXPECT_LT(bias_counts.maxCoeff(), 0.8);
}

bool same_record(const OnboardSlotRecord& a, const OnboardSlotRecord& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() &&
           std::memcmp(x.data(), y.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
  };
  return a.time_us == b.time_us && same(a.truth.position_ned_m, b.truth.position_ned_m) &&
         same(a.truth.velocity_body_m_s, b.truth.velocity_body_m_s) &&
         same(a.truth.q_ned_body.coeffs(), b.truth.q_ned_body.coeffs()) &&
         same(a.truth.rate_body_rad_s, b.truth.rate_body_rad_s) &&
         same(a.truth.rotor_speed_rad_s, b.truth.rotor_speed_rad_s) && same(a.filter_euler_rad, b.filter_euler_rad) &&
         same(a.motor_voltage_V, b.motor_voltage_V) &&
         a.input.gyro_x == b.input.gyro_x && a.input.gyro_y == b.input.gyro_y &&
         a.input.gyro_z == b.input.gyro_z && a.input.acc_x == b.input.acc_x && a.input.acc_y == b.input.acc_y &&
         a.input.mag_x == b.input.mag_x && a.input.mag_y == b.input.mag_y && a.input.mag_z == b.input.mag_z &&
         a.input.command.rc.throttle_ticks == b.input.command.rc.throttle_ticks &&
         std::memcmp(a.output.control.motor_pwm, b.output.control.motor_pwm, sizeof(a.output.control.motor_pwm)) == 0;
}

TEST(OnboardFlight, SameSeedSameFlightBitForBit) {
  OnboardFlightConfig c = with_hit(OnboardFlightConfig{});
  c.disturbances[0].start_us = 1'000'000;
  c.duration_us = 2'500'000;
  c.seed = 7;
  const auto a = fly(c);
  // The same flight cut into run_until pieces at odd microseconds.
  std::vector<OnboardSlotRecord> b;
  {
    OnboardFlight flight(c);
    OnboardObservers obs;
    obs.slot = [&](const OnboardSlotRecord& r) { b.push_back(r); };
    const std::array<std::uint64_t, 4> cuts{123'457, 1'000'001, 1'777'777, c.duration_us};
    for (const std::uint64_t t : cuts) flight.run_until(t, obs);
  }
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(same_record(a[i], b[i])) << "slot " << i;
  // Sampling never moves the trajectory: without the IR channels (fewer state samples, at
  // other instants) the truth and the flight are the same bit for bit.
  OnboardFlightConfig no_ir = c;
  no_ir.ir_enabled = false;
  const auto e = fly(no_ir);
  ASSERT_EQ(a.size(), e.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(same_record(a[i], e[i])) << "slot " << i;
  c.seed = 8;
  const auto d = fly(c);
  ASSERT_EQ(a.size(), d.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += same_record(a[i], d[i]) ? 0 : 1;
  EXPECT_GT(differ, a.size() / 2);
}

TEST(OnboardFlight, EveryAdcChannelCarriesItsSimulatedSensor) {
  // Noise-free, level, 2 m above the floor in the room's centre, heading north, still held
  // (release at 100 ms): the downlink words (Table 8-2) are the App. C counts of the truth.
  OnboardFlightConfig c = noise_free();
  c.duration_us = 90'000;
  OnboardFlight flight(c);
  std::array<int, onboard::kDownlinkAddressCount> word{};
  word.fill(-1);
  OnboardObservers obs;
  obs.loop = [&](const onboard::LoopEvent& ev) {
    for (int i = 0; i < ev.downlink_count; ++i) word[ev.downlink_address[i]] = ev.downlink_value[i];
  };
  flight.run(obs);
  const double g = c.vehicle.gravity_m_s2;
  EXPECT_EQ(word[0], 512);                                                      // acc x
  EXPECT_EQ(word[1], 512);                                                      // acc y
  EXPECT_EQ(word[2], std::lround(512.0 - g / c.scale.acc_m_s2_per_count));      // acc z: -g
  EXPECT_EQ(word[3], 1000);                                                     // mag x: 2000 cos 60
  EXPECT_EQ(word[4], 0);                                                        // mag y
  EXPECT_EQ(word[5], 1732);                                                     // mag z: 2000 sin 60
  // IR X1 looks at x = 4 m from x = 2.04 m; Z1 at the floor from 0.01 m below the CoG.
  auto ir = [](double d) { return std::lround(905.65 / (d + 0.015)); };
  EXPECT_EQ(word[6], ir(4.0 - 2.04));   // X1 forward
  EXPECT_EQ(word[7], ir(2.0 - 0.04));   // X2 backward
  EXPECT_EQ(word[8], ir(4.0 - 2.04));   // Y1 right
  EXPECT_EQ(word[10], ir(2.0 - 0.01));  // Z1 down
  EXPECT_EQ(word[11], ir(4.0 - 2.0 - 0.01));  // Z2 up: the ceiling at 4 m
  EXPECT_EQ(word[12], 512);             // gyros at rest
  EXPECT_EQ(word[13], 512);
  EXPECT_EQ(word[14], 512);
  EXPECT_EQ(word[15], std::lround(11.1 / (15.0 / 1023.0)));  // battery
  EXPECT_EQ(word[16], flight.throttle_ticks());               // RC as sampled
  EXPECT_EQ(word[17], 3000);
  EXPECT_EQ(word[19], 3000);
}

TEST(OnboardFlight, EverySampleSeesTheStateAtItsOwnMicrosecond) {
  // A level yaw spin at 1 rad/s with every feedback gain 0: psi is smooth, so the state at a
  // slot instant (between 1-kHz grid points) lies on the line between its grid neighbours and
  // differs from the earlier one by r * (t - t_grid).
  OnboardFlightConfig c = noise_free();
  c.release_us = 0;
  c.initial.rate_body_rad_s = Eigen::Vector3d(0.0, 0.0, 1.0);
  c.duration_us = 300'000;
  onboard::ControllerGains& g = c.onboard.control.gains;
  g.rate_roll_q8 = g.rate_pitch_q8 = g.rate_yaw_q8 = 0;
  g.angle_roll_q8 = g.angle_pitch_q8 = g.angle_yaw_q8 = 0;
  std::vector<double> grid_psi;
  std::vector<OnboardSlotRecord> slots;
  OnboardFlight flight(c);
  OnboardObservers obs;
  obs.physics = [&](std::uint64_t t_us, const vehicle::VehicleState& x) {
    ASSERT_EQ(t_us, 1000u * grid_psi.size());
    grid_psi.push_back(vehicle::euler_rad(x)(2));
  };
  obs.slot = [&](const OnboardSlotRecord& r) { slots.push_back(r); };
  flight.run(obs);
  ASSERT_GT(slots.size(), 100u);
  for (const OnboardSlotRecord& r : slots) {
    const std::size_t k = r.time_us / 1000;
    ASSERT_LT(k + 1, grid_psi.size());
    const double frac = static_cast<double>(r.time_us % 1000) / 1000.0;
    const double psi = r.truth_euler_rad(2);
    EXPECT_NEAR(psi, grid_psi[k] + frac * (grid_psi[k + 1] - grid_psi[k]), 1e-6) << r.time_us;
    EXPECT_NEAR(psi - grid_psi[k], frac * 1e-3 * r.truth.rate_body_rad_s(2), 1e-6) << r.time_us;
    // The gyro Z reading of this slot (0.33 ms earlier, rate decaying slowly) is the rate in counts.
    EXPECT_NEAR(r.input.gyro_z, 512.0 + r.truth.rate_body_rad_s(2) / c.scale.gyro_z_rad_s_per_count, 0.6);
  }
}

TEST(OnboardFlight, PwmTakesEffectAtTheMicrosecondOfItsSlot) {
  // Rebuild the 1-kHz truth from step_rk4 alone: each grid step from the previous grid state,
  // split at every slot instant inside it, with the voltages the slots report. A throttle step
  // at 150 ms makes the voltages move.
  OnboardFlightConfig c = noise_free();
  c.duration_us = 300'000;
  c.rc_schedule = [](std::uint64_t t_us) {
    onboard::RcCommand rc{0, 3000, 3000, 3000};  // 0 = hover throttle
    if (t_us >= 150'000) rc.throttle_ticks = 2900;
    return rc;
  };
  std::vector<vehicle::VehicleState> grid;
  std::vector<std::pair<std::uint64_t, Eigen::Vector4d>> voltages;
  OnboardFlight flight(c);
  OnboardObservers obs;
  obs.physics = [&](std::uint64_t, const vehicle::VehicleState& x) { grid.push_back(x); };
  obs.slot = [&](const OnboardSlotRecord& r) { voltages.emplace_back(r.time_us, r.motor_voltage_V); };
  flight.run(obs);
  ASSERT_EQ(grid.size(), 301u);
  EXPECT_GT(voltages.back().second(0), voltages.front().second(0) + 1.0);  // the step arrived
  std::size_t checked = 0;
  const vehicle::VehicleModel model(c.vehicle);
  for (std::uint64_t k = c.release_us / 1000 + 1; k + 1 < grid.size(); ++k) {
    const std::uint64_t t0 = 1000 * k;
    const std::uint64_t t1 = t0 + 1000;
    std::size_t j = 0;  // the last slot at or before t0 sets the voltage held from t0
    while (j + 1 < voltages.size() && voltages[j + 1].first <= t0) ++j;
    vehicle::VehicleState x = grid[k];
    std::uint64_t t = t0;
    Eigen::Vector4d v = voltages[j].second;
    for (std::size_t i = j + 1; i < voltages.size() && voltages[i].first < t1; ++i) {
      x = model.step_rk4(x, v, static_cast<double>(voltages[i].first - t) * 1e-6);
      t = voltages[i].first;
      v = voltages[i].second;
      ++checked;
    }
    x = model.step_rk4(x, v, static_cast<double>(t1 - t) * 1e-6);
    ASSERT_TRUE(vehicle::to_vector(x) == vehicle::to_vector(grid[k + 1])) << "grid step " << k;
  }
  EXPECT_GT(checked, 50u);  // slots inside grid steps were exercised
}

TEST(OnboardFlight, AccelerometerReadsTheSpecificForceNotTheTilt) {
  // (5-4): in flight the accelerometer feels thrust and drag, not gravity's direction. Noise-free:
  // rolled 10+ deg by the hit, A_y stays near its null although (8-1b) at rest would read
  // -g sin(phi) = -20 counts; and a throttle step up reads as more than 1 g on z.
  OnboardFlightConfig c = with_hit(noise_free());
  c.duration_us = kHitUs + 300'000;
  double peak_roll_deg = 0.0;
  int acc_y_at_peak = 0;
  for (const OnboardSlotRecord& r : fly(c)) {
    const double roll = rad_to_deg(r.truth_euler_rad(0));
    if (r.time_us > kHitUs && roll > peak_roll_deg) {
      peak_roll_deg = roll;
      acc_y_at_peak = static_cast<int>(r.input.acc_y) - 512;
    }
  }
  EXPECT_GT(peak_roll_deg, 10.0);
  EXPECT_LE(std::abs(acc_y_at_peak), 3);

  OnboardFlightConfig climb = noise_free();
  climb.duration_us = 400'000;
  climb.rc_schedule = [](std::uint64_t t_us) {
    return onboard::RcCommand{static_cast<std::uint16_t>(t_us >= 150'000 ? 2900 : 0), 3000, 3000, 3000};
  };
  OnboardFlight flight(climb);
  int acc_z_hover = -1, acc_z_climb = -1;
  OnboardObservers obs;
  obs.loop = [&](const onboard::LoopEvent& ev) {
    for (int i = 0; i < ev.downlink_count; ++i) {
      if (ev.downlink_address[i] != 2) continue;  // accelerometer Z
      if (ev.time_us > 110'000 && ev.time_us < 150'000) acc_z_hover = ev.downlink_value[i];
      if (ev.time_us > 350'000) acc_z_climb = ev.downlink_value[i];
    }
  };
  flight.run(obs);
  EXPECT_NEAR(acc_z_hover, 512 - 100, 1);  // -T/m = -g at hover
  EXPECT_LT(acc_z_climb, 512 - 110);        // -T/m beyond -1.1 g while the thrust is up
}

TEST(OnboardFlight, GyroRailsAreClippedAndCounted) {
  // 20 rad/s of roll is beyond the 10-bit range (511 counts of 0.0275 rad/s).
  OnboardFlightConfig c = noise_free();
  c.release_us = 0;
  c.initial.rate_body_rad_s = Eigen::Vector3d(20.0, 0.0, 0.0);
  c.duration_us = 3'000;
  AdcClipCounts clips;
  const auto slots = fly(c, &clips);
  ASSERT_FALSE(slots.empty());
  EXPECT_EQ(slots.front().input.gyro_x, 1023);
  EXPECT_GT(clips.gyro, 0u);
  EXPECT_EQ(clips.acc, 0u);
}

TEST(OnboardFlight, StaticZeroMeasurementAbsorbsTheInitialBias) {
  OnboardFlightConfig c;
  c.duration_us = 0;
  const OnboardFlight measured(c);
  // Null 512 plus the A-2 bias of one count; the accelerometer mean keeps 15/sqrt(1024) counts of noise.
  EXPECT_EQ(measured.sensor_zero().gyro_x, 513);
  EXPECT_EQ(measured.sensor_zero().gyro_y, 513);
  EXPECT_EQ(measured.sensor_zero().gyro_z, 513);
  EXPECT_NEAR(measured.sensor_zero().acc_x, 513, 1);
  EXPECT_NEAR(measured.sensor_zero().acc_y, 513, 1);
  c.static_zero_samples = 0;
  const OnboardFlight nominal(c);
  EXPECT_EQ(nominal.sensor_zero().gyro_x, c.onboard.zero.gyro_x);
  EXPECT_EQ(nominal.sensor_zero().acc_y, c.onboard.zero.acc_y);
}

TEST(OnboardFlight, HeightFeedbackFromTheTruthHoldsTheAltitude) {
  OnboardFlightConfig c;
  c.seed = 3;  // without height feedback this flight climbs 1.1 m in 20 s
  c.height_feedback = true;
  c.onboard.control.gains.height_q8 = 10;     // 0.039 PWM per mm
  c.onboard.control.gains.climb_rate_q8 = 7;  // 0.027 PWM per mm/s
  double max_dz = 0.0;
  for (const OnboardSlotRecord& r : fly(c)) {
    max_dz = std::max(max_dz, std::abs(r.truth.position_ned_m.z() - c.initial.position_ned_m.z()));
  }
  std::printf("height feedback: max |dz| %.3f m over 20 s\n", max_dz);
  EXPECT_LT(max_dz, 0.2);
}

TEST(OnboardFlight, BadConfigurationsAreRejectedByName) {
  auto message = [](OnboardFlightConfig c) {
    try {
      OnboardFlight f(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  OnboardFlightConfig c;
  c.physics_period_us = 0;
  EXPECT_NE(message(c).find("physics_period_us"), std::string::npos);
  c = OnboardFlightConfig{};
  c.errors.gyro_noise_sigma_rad_s(1) = -0.1;
  EXPECT_NE(message(c).find("gyro_noise_sigma_rad_s"), std::string::npos);
  c = OnboardFlightConfig{};
  c.mag.magnitude_counts = 40000.0;
  EXPECT_NE(message(c).find("mag.magnitude_counts"), std::string::npos);
  c = OnboardFlightConfig{};
  c.onboard.roll.angle_limit = 0;
  EXPECT_NE(message(c).find("bad_angle_limit"), std::string::npos);
  c = OnboardFlightConfig{};
  c.height_feedback = true;
  EXPECT_NE(message(c).find("height_feedback"), std::string::npos);
  c = OnboardFlightConfig{};
  c.disturbances.push_back(torque_pulse(Eigen::Vector3d(1.0, 0.0, 0.0), 10, 0));
  EXPECT_NE(message(c).find("OnboardFlightConfig.disturbances[0].duration_us"), std::string::npos);
  c = OnboardFlightConfig{};
  c.battery_V = std::nan("");
  EXPECT_NE(message(c).find("battery_V"), std::string::npos);
  c = OnboardFlightConfig{};
  c.disturbances.push_back(torque_pulse(Eigen::Vector3d(1.0, 0.0, 0.0), c.release_us - 1, 10));
  EXPECT_NE(message(c).find("OnboardFlightConfig.disturbances[0].start_us"), std::string::npos);
  c = OnboardFlightConfig{};
  c.initial.rate_body_rad_s(0) = 0.1;  // held still until release_us
  EXPECT_NE(message(c).find("initial"), std::string::npos);
  c.release_us = 0;
  EXPECT_EQ(message(c), "no exception");
  EXPECT_EQ(message(OnboardFlightConfig{}), "no exception");
}

}  // namespace
}  // namespace quadnav::hil
