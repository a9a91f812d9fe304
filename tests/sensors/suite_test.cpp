// The sensor suite: rates, determinism, stream independence, CSV rows, validation.

#include "quadnav/records/sensors_csv.hpp"
#include "quadnav/sensors/suite.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"

namespace {

using Eigen::Vector3d;
using quadnav::math::deg_to_rad;
using quadnav::math::IrSensor;
using quadnav::math::Wall;
using quadnav::sensors::SensorConfig;
using quadnav::records::SensorSample;
using quadnav::sensors::SimulatedSample;
using quadnav::sensors::SensorSuite;
using quadnav::sensors::SensorTruth;

constexpr std::size_t idx(IrSensor s) { return static_cast<std::size_t>(s); }

// A smooth flight through the middle of the default 4 m room.
SensorTruth truth_at(std::uint64_t time_us) {
  const double t = static_cast<double>(time_us) * 1e-6;
  SensorTruth truth;
  truth.position_ned_m = Vector3d(2.0 + 0.3 * std::sin(0.5 * t), 2.0 + 0.2 * std::cos(0.3 * t),
                                  -1.8 - 0.2 * std::sin(0.2 * t));
  truth.q_ned_body = quadnav::math::quat_from_euler(0.05 * std::sin(t), 0.04 * std::cos(0.7 * t), 0.3 * t);
  truth.rate_body_rad_s = Vector3d(0.05 * std::cos(t), -0.03 * std::sin(0.7 * t), 0.3);
  truth.specific_force_body_m_s2 = Vector3d(0.1 * std::sin(t), 0.0, -9.806);
  return truth;
}

struct Counts {
  int gyro = 0, acc = 0, mag = 0, rows = 0;
  std::array<int, 6> ir{};
};

Counts fly(SensorSuite& suite, std::uint64_t duration_us, std::uint64_t step_us,
           std::vector<SensorSample>* log = nullptr, bool moving = false,
           std::vector<Vector3d>* biases = nullptr) {
  Counts c;
  SimulatedSample sim;
  const SensorSample& s = sim.measured;
  const SensorTruth fixed = [] {
    SensorTruth t;
    t.position_ned_m = Vector3d(2.0, 2.0, -2.0);
    return t;
  }();
  for (std::uint64_t t = 0; t < duration_us; t += step_us) {
    suite.sample(t, moving ? truth_at(t) : fixed, sim);
    c.gyro += s.gyro_rad_s ? 1 : 0;
    c.acc += s.acc_m_s2 ? 1 : 0;
    c.mag += s.mag ? 1 : 0;
    for (std::size_t k = 0; k < 6; ++k) c.ir[k] += s.ir_m[k] ? 1 : 0;
    c.rows += s.any() ? 1 : 0;
    if (log) log->push_back(s);
    if (biases) biases->push_back(sim.truth.gyro_bias_rad_s);
  }
  return c;
}

TEST(Suite, EachSensorAtItsOwnRateExactCounts) {
  SensorConfig config;
  // X1 as the short-range GP2Y0A02YK, 0.96 m from its wall; the rest default (GP2Y0A700K0F).
  config.ir[idx(IrSensor::kX1)].channel = quadnav::sensors::kGp2y0a02yk;
  SensorSuite suite(config, 1);
  Counts c;
  SimulatedSample sim;
  const SensorSample& s = sim.measured;
  SensorTruth truth;
  truth.position_ned_m = Vector3d(3.0, 2.0, -2.0);
  for (std::uint64_t t = 0; t < 10'000'000; t += 1000) {
    suite.sample(t, truth, sim);
    c.gyro += s.gyro_rad_s ? 1 : 0;
    c.acc += s.acc_m_s2 ? 1 : 0;
    c.mag += s.mag ? 1 : 0;
    for (std::size_t k = 0; k < 6; ++k) c.ir[k] += s.ir_m[k] ? 1 : 0;
  }
  EXPECT_EQ(c.gyro, 1000);
  EXPECT_EQ(c.acc, 1000);
  EXPECT_EQ(c.mag, 1000);
  EXPECT_EQ(c.ir[idx(IrSensor::kX1)], 260);
  for (IrSensor k : {IrSensor::kX2, IrSensor::kY1, IrSensor::kY2, IrSensor::kZ1, IrSensor::kZ2}) {
    EXPECT_EQ(c.ir[idx(k)], 700) << quadnav::math::ir_sensor_name(k);
  }
  EXPECT_EQ(suite.ticks_missed(), 0u);
}

TEST(Suite, SteppingAtNextSampleTimeGivesTheSameSamples) {
  // a is called every microsecond; b only at next_sample_time_us(). They must produce the same
  // samples at the same times: no due tick is skipped by jumping.
  SensorSuite a(SensorConfig{}, 5), b(SensorConfig{}, 5);
  SimulatedSample sim;
  const SensorSample& s = sim.measured;
  std::vector<SensorSample> la, lb;
  constexpr std::uint64_t kEnd = 2'000'000;
  for (std::uint64_t t = 0; t < kEnd; ++t) {
    a.sample(t, truth_at(t), sim);
    if (s.any()) la.push_back(s);
  }
  int calls = 0;
  for (std::uint64_t t = 0; t < kEnd; t = b.next_sample_time_us()) {
    b.sample(t, truth_at(t), sim);
    ++calls;
    ASSERT_GT(b.next_sample_time_us(), t);
    if (s.any()) lb.push_back(s);
  }
  ASSERT_EQ(la.size(), lb.size());
  EXPECT_GT(la.size(), 300u);
  EXPECT_LT(calls, 1000);  // far fewer calls than microseconds
  for (std::size_t i = 0; i < la.size(); ++i) {
    ASSERT_EQ(la[i].time_us, lb[i].time_us);
    ASSERT_EQ(la[i].gyro_rad_s, lb[i].gyro_rad_s);
    ASSERT_EQ(la[i].mag, lb[i].mag);
    ASSERT_EQ(la[i].ir_m, lb[i].ir_m);
  }
}

bool same_bits(double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; }

void expect_identical(const std::optional<Vector3d>& a, const std::optional<Vector3d>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (!a) return;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits((*a)(i), (*b)(i)));
}

TEST(Suite, SameSeedSameSamplesBitForBit) {
  std::vector<SensorSample> la, lb;
  std::vector<Vector3d> ba, bb;
  SensorSuite a(SensorConfig{}, 77), b(SensorConfig{}, 77);
  fly(a, 3'000'000, 1000, &la, true, &ba);
  fly(b, 3'000'000, 1000, &lb, true, &bb);
  ASSERT_EQ(la.size(), lb.size());
  int ir_values = 0;
  for (std::size_t i = 0; i < la.size(); ++i) {
    expect_identical(la[i].gyro_rad_s, lb[i].gyro_rad_s);
    expect_identical(la[i].acc_m_s2, lb[i].acc_m_s2);
    expect_identical(la[i].mag, lb[i].mag);
    for (std::size_t k = 0; k < 6; ++k) {
      ASSERT_EQ(la[i].ir_m[k].has_value(), lb[i].ir_m[k].has_value());
      if (la[i].ir_m[k]) {
        EXPECT_TRUE(same_bits(*la[i].ir_m[k], *lb[i].ir_m[k]));
        ++ir_values;
      }
    }
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(same_bits(ba[i](j), bb[i](j)));
  }
  EXPECT_GT(ir_values, 1000);
}

TEST(Suite, DifferentSeedDifferentSamples) {
  std::vector<SensorSample> la, lb;
  SensorSuite a(SensorConfig{}, 77), b(SensorConfig{}, 78);
  fly(a, 1'000'000, 1000, &la, true);
  fly(b, 1'000'000, 1000, &lb, true);
  int gyro_equal = 0, gyro_total = 0, ir_equal = 0;
  for (std::size_t i = 0; i < la.size(); ++i) {
    if (la[i].gyro_rad_s) {
      ++gyro_total;
      gyro_equal += (*la[i].gyro_rad_s == *lb[i].gyro_rad_s) ? 1 : 0;
    }
    if (la[i].ir_m[0] && lb[i].ir_m[0]) ir_equal += (*la[i].ir_m[0] == *lb[i].ir_m[0]) ? 1 : 0;
  }
  EXPECT_EQ(gyro_total, 100);
  EXPECT_EQ(gyro_equal, 0);
  EXPECT_EQ(ir_equal, 0);
  // Seed s's accelerometer stream is not seed s+1's gyro stream (see stream_seed).
  for (std::size_t i = 0; i < la.size(); ++i) {
    if (la[i].acc_m_s2 && lb[i].gyro_rad_s) {
      EXPECT_NE(la[i].acc_m_s2->x() - 0.0981, lb[i].gyro_rad_s->x());
    }
  }
}

TEST(Suite, EnablingOneSensorDoesNotChangeAnothersNoise) {
  SensorConfig reduced;
  reduced.mag.enabled = false;
  reduced.ir[idx(IrSensor::kX2)].enabled = false;
  reduced.ir[idx(IrSensor::kY1)].channel.rate_hz = 10.0;  // and another sensor's rate changed
  std::vector<SensorSample> full_log, reduced_log;
  SensorSuite full(SensorConfig{}, 9), part(reduced, 9);
  fly(full, 2'000'000, 1000, &full_log, true);
  fly(part, 2'000'000, 1000, &reduced_log, true);
  for (std::size_t i = 0; i < full_log.size(); ++i) {
    expect_identical(full_log[i].gyro_rad_s, reduced_log[i].gyro_rad_s);
    expect_identical(full_log[i].acc_m_s2, reduced_log[i].acc_m_s2);
    EXPECT_FALSE(reduced_log[i].mag);
    EXPECT_FALSE(reduced_log[i].ir_m[idx(IrSensor::kX2)]);
    for (IrSensor k : {IrSensor::kX1, IrSensor::kY2, IrSensor::kZ1, IrSensor::kZ2}) {
      ASSERT_EQ(full_log[i].ir_m[idx(k)].has_value(), reduced_log[i].ir_m[idx(k)].has_value());
      if (full_log[i].ir_m[idx(k)]) {
        EXPECT_TRUE(same_bits(*full_log[i].ir_m[idx(k)], *reduced_log[i].ir_m[idx(k)]));
      }
    }
  }
}

TEST(Suite, LargeYawX1SeesTheYWall) {
  SensorConfig config;
  for (auto& ir : config.ir) ir.channel.noise_sigma_m = 0.0;
  SensorSuite suite(config, 3);
  SensorTruth truth;
  truth.position_ned_m = Vector3d(2.0, 3.0, -1.0);
  truth.q_ned_body = quadnav::math::quat_from_euler(0.0, 0.0, deg_to_rad(60.0));
  SimulatedSample sim;
  suite.sample(0, truth, sim);
  const SensorSample& s = sim.measured;
  ASSERT_TRUE(s.ir_m[idx(IrSensor::kX1)]);
  EXPECT_EQ(*sim.truth.ir_wall[idx(IrSensor::kX1)], Wall::kYFar);
  EXPECT_NEAR(*s.ir_m[idx(IrSensor::kX1)], 1.0 / std::sin(deg_to_rad(60.0)) - 0.04, 1e-12);
  // Y2 looks along -y_body = [sin 60, -cos 60, 0] (heading 330 deg): it reaches x = 4 after
  // 2/sin 60 = 2.31 m, before y = 0 (after 3/cos 60 = 6 m).
  ASSERT_TRUE(s.ir_m[idx(IrSensor::kY2)]);
  EXPECT_EQ(*sim.truth.ir_wall[idx(IrSensor::kY2)], Wall::kXFar);
  EXPECT_NEAR(*s.ir_m[idx(IrSensor::kY2)], 2.0 / std::sin(deg_to_rad(60.0)) - 0.04, 1e-12);
}

TEST(Suite, TrueBiasesAreReportedAndWalk) {
  SensorSuite suite(SensorConfig{}, 4);
  SimulatedSample s;
  suite.sample(0, SensorTruth{}, s);
  EXPECT_EQ(s.truth.gyro_bias_rad_s, SensorConfig{}.gyro.initial_bias_rad_s);
  EXPECT_EQ(s.truth.acc_bias_m_s2, SensorConfig{}.accel.initial_bias_m_s2);
  for (std::uint64_t t = 1000; t <= 1'000'000; t += 1000) suite.sample(t, SensorTruth{}, s);
  EXPECT_EQ(s.truth.gyro_bias_rad_s, suite.gyro_bias_rad_s());
  EXPECT_NE(s.truth.gyro_bias_rad_s, SensorConfig{}.gyro.initial_bias_rad_s);
}

// The sensors' part of the metadata, and through it the sensors.csv columns of a flight.
TEST(Suite, DescribeGivesTheMetadataAndTheColumns) {
  SensorConfig config;
  quadnav::records::LogMetadata meta;
  quadnav::sensors::describe(config, meta);
  ASSERT_TRUE(meta.room && meta.magnetometer);
  EXPECT_EQ(meta.magnetometer->unit, "norm");
  EXPECT_EQ(*meta.magnetometer->declination_rad, config.mag.declination_rad);
  EXPECT_EQ(*meta.gyro.rate_hz, 100.0);
  EXPECT_EQ(meta.ir_mask(), 0x3F);
  EXPECT_EQ(meta.ir[idx(IrSensor::kX2)]->offset_body_m, config.ir[idx(IrSensor::kX2)].offset_body_m);
  EXPECT_EQ(meta.ir[idx(IrSensor::kX1)]->type, "GP2Y0A700K0F");
  // Z1 is the fused pair (9-1-4): readings from the near sensor's 0.2 m to the far one's 5.5 m.
  EXPECT_EQ(meta.ir[idx(IrSensor::kZ1)]->type, "GP2Y0A700K0F+GP2Y0A02YK");
  EXPECT_EQ(meta.ir[idx(IrSensor::kZ1)]->min_range_m, 0.2);
  EXPECT_EQ(meta.ir[idx(IrSensor::kZ1)]->max_range_m, 5.5);
  const auto all = quadnav::records::sensor_columns(meta).names();
  ASSERT_EQ(all.size(), 16u);
  EXPECT_EQ(all.front(), "t_s");
  EXPECT_EQ(all[7], "mag_x_norm");
  EXPECT_EQ(all.back(), "ir_z2_m");
  config.mag.enabled = false;
  config.ir[idx(IrSensor::kZ2)].enabled = false;
  quadnav::sensors::describe(config, meta);
  EXPECT_FALSE(meta.magnetometer);
  EXPECT_EQ(meta.ir_mask(), 0x1F);
  const auto cols = quadnav::records::sensor_columns(meta).names();
  ASSERT_EQ(cols.size(), 12u);
  EXPECT_EQ(std::find(cols.begin(), cols.end(), "mag_x_norm"), cols.end());
  EXPECT_EQ(cols.back(), "ir_z1_m");
}

TEST(Suite, NothingDueGivesAnEmptySample) {
  SensorSuite suite(SensorConfig{}, 2);
  SimulatedSample s;
  suite.sample(0, truth_at(0), s);  // everything samples at t = 0
  EXPECT_TRUE(s.measured.gyro_rad_s && s.measured.acc_m_s2 && s.measured.mag && s.measured.ir_m[0]);
  // 1 ms later nothing is due (100 Hz, 70 Hz): no row would be written...
  suite.sample(1000, truth_at(1000), s);
  EXPECT_FALSE(s.measured.any());
  // ...and at 10 ms the IMU samples while the 70 Hz rangers do not.
  suite.sample(10'000, truth_at(10'000), s);
  EXPECT_TRUE(s.measured.any());
  EXPECT_EQ(s.measured.time_us, 10'000u);
  EXPECT_TRUE(s.measured.gyro_rad_s);
  EXPECT_FALSE(s.measured.ir_m[0]);
}

TEST(Suite, InvalidConfigNamesTheField) {
  auto message = [](const SensorConfig& c) -> std::string {
    try {
      SensorSuite suite(c, 0);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  SensorConfig c;
  c.gyro.noise_sigma_rad_s.y() = -1.0;
  EXPECT_NE(message(c).find("sensors.gyro.noise_sigma_rad_s.y"), std::string::npos) << message(c);
  c = SensorConfig{};
  c.ir[idx(IrSensor::kZ1)].near_channel.max_range_m = 0.1;  // below its min 0.2
  EXPECT_NE(message(c).find("sensors.ir.Z1.near_channel.max_range_m"), std::string::npos) << message(c);
  c = SensorConfig{};
  c.mag.rate_hz = 0.0;
  EXPECT_NE(message(c).find("sensors.mag.rate_hz"), std::string::npos) << message(c);
  c = SensorConfig{};
  c.room.z_room_m = std::nan("");
  EXPECT_NE(message(c).find("sensors.room.z_room_m"), std::string::npos) << message(c);
  EXPECT_EQ(message(SensorConfig{}), "");
}

}  // namespace
