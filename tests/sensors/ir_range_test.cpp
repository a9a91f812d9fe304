// Infrared range model (5-9...5-11): exact first hit, range gating, fused pair, noise.

#include "quadnav/sensors/ir_range.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "quadnav/math/rotation.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using quadnav::math::dcm_from_euler;
using quadnav::math::deg_to_rad;
using quadnav::math::IrSensor;
using quadnav::math::Room;
using quadnav::math::Wall;
using quadnav::sensors::Generator;
using quadnav::sensors::IrConfig;
using quadnav::sensors::IrRangeModel;
using quadnav::sensors::make_generator;

IrConfig single(const quadnav::sensors::IrChannel& channel, double sigma = 0.0) {
  IrConfig c;
  c.channel = channel;
  c.channel.noise_sigma_m = sigma;
  c.fused_pair = false;
  c.offset_body_m.setZero();
  return c;
}

struct RangeStats {
  int count = 0;
  int below_min = 0;
  int above_max = 0;
  double sum = 0, sum_sq = 0;
};

// Calls the model every 1 ms for duration_s at a fixed pose.
RangeStats run_at(IrRangeModel& ir, const Vector3d& p, const Matrix3d& R, double duration_s,
        std::uint64_t seed = 1) {
  Generator gen = make_generator(seed, 3), near_gen = make_generator(seed, 9);
  RangeStats r;
  const auto end = static_cast<std::uint64_t>(duration_s * 1e6);
  for (std::uint64_t t = 0; t < end; t += 1000) {
    const auto reading = ir.sample(t, p, R, gen, near_gen);
    if (!reading) continue;
    ++r.count;
    r.sum += reading->range_m;
    r.sum_sq += reading->range_m * reading->range_m;
    if (reading->range_m < ir.config().channel.min_range_m) ++r.below_min;
    if (reading->range_m > ir.config().channel.max_range_m) ++r.above_max;
  }
  return r;
}

TEST(IrRange, AbsentOutsideRangeNeverClamped) {
  const Room room{};
  const Matrix3d I = Matrix3d::Identity();
  // GP2Y0A02YK on X1 (0.20-1.50 m, 26 Hz), level: range = x_room - x.
  {
    IrRangeModel ir(IrSensor::kX1, single(quadnav::sensors::kGp2y0a02yk), room);
    EXPECT_EQ(run_at(ir, Vector3d(4.0 - 0.19, 2, -1), I, 10.0).count, 0);  // too close
  }
  {
    IrRangeModel ir(IrSensor::kX1, single(quadnav::sensors::kGp2y0a02yk), room);
    EXPECT_EQ(run_at(ir, Vector3d(4.0 - 1.51, 2, -1), I, 10.0).count, 0);  // too far
  }
  {
    IrRangeModel ir(IrSensor::kX1, single(quadnav::sensors::kGp2y0a02yk), room);
    EXPECT_EQ(run_at(ir, Vector3d(4.0 - 0.21, 2, -1), I, 10.0).count, 260);  // just inside
  }
  {
    // Inside the range but noisy: the noisy value may leave the range and is kept as it is.
    IrRangeModel ir(IrSensor::kX1, single(quadnav::sensors::kGp2y0a02yk, 0.1), room);
    const RangeStats r = run_at(ir, Vector3d(4.0 - 0.22, 2, -1), I, 10.0);
    EXPECT_EQ(r.count, 260);
    EXPECT_GT(r.below_min, 50);  // ~42 % of N(0.22, 0.1) lies below 0.20
  }
  {
    IrRangeModel ir(IrSensor::kX1, single(quadnav::sensors::kGp2y0a02yk, 0.1), room);
    const RangeStats r = run_at(ir, Vector3d(4.0 - 1.48, 2, -1), I, 10.0);
    EXPECT_EQ(r.count, 260);
    EXPECT_GT(r.above_max, 50);
  }
}

TEST(IrRange, LongRangeSensorRateAndRange) {
  const Room room{8.0, 8.0, 8.0, 0.0};
  const Matrix3d I = Matrix3d::Identity();
  for (double d : {0.99, 1.01, 3.0, 5.49, 5.51}) {
    IrRangeModel ir(IrSensor::kY2, single(quadnav::sensors::kGp2y0a700k0f), room);
    const bool in_range = d >= 1.0 && d <= 5.5;
    EXPECT_EQ(run_at(ir, Vector3d(4, d, -4), I, 10.0).count, in_range ? 700 : 0) << d;
  }
}

TEST(IrRange, FusedDownwardPairSwitchesAtOneMetre) {
  const Room room{4.0, 4.0, 8.0, 0.0};
  const Matrix3d I = Matrix3d::Identity();
  IrConfig c = quadnav::sensors::default_ir_config(IrSensor::kZ1);
  ASSERT_TRUE(c.fused_pair);
  c.channel.noise_sigma_m = 0.3;       // far sensor
  c.near_channel.noise_sigma_m = 0.01;  // near sensor: tell them apart by their noise
  const double offset = c.offset_body_m.z();
  EXPECT_DOUBLE_EQ(offset, 0.01);  // App. C
  struct Case { double height_m; int count; double sigma; };
  for (const Case& k : {Case{0.15, 0, 0.0}, Case{0.5, 260, 0.01}, Case{0.98, 260, 0.01},
                        Case{1.2, 700, 0.3}, Case{4.0, 700, 0.3}, Case{5.6, 0, 0.0}}) {
    IrRangeModel ir(IrSensor::kZ1, c, room);
    const RangeStats r = run_at(ir, Vector3d(2, 2, -k.height_m), I, 10.0);
    EXPECT_EQ(r.count, k.count) << "height " << k.height_m;
    if (r.count == 0) continue;
    const double d = k.height_m - offset;  // the sensor sits 1 cm below the CoG
    const double mean = r.sum / r.count;
    const double sd = std::sqrt(r.sum_sq / r.count - mean * mean);
    EXPECT_NEAR(mean, d, 4.0 * k.sigma / std::sqrt(r.count)) << "height " << k.height_m;
    EXPECT_NEAR(sd, k.sigma, 0.15 * k.sigma) << "height " << k.height_m;
  }
}

TEST(IrRange, LargeYawSeesTheOtherWall) {
  const Room room{};
  IrConfig c = quadnav::sensors::default_ir_config(IrSensor::kX1);
  c.channel.noise_sigma_m = 0.0;
  IrRangeModel ir(IrSensor::kX1, c, room);
  Generator gen = make_generator(1, 3), near_gen = make_generator(1, 9);
  const auto reading =
      ir.sample(0, Vector3d(2.0, 3.0, -1.0), dcm_from_euler(0.0, 0.0, deg_to_rad(60.0)), gen, near_gen);
  ASSERT_TRUE(reading);
  EXPECT_EQ(reading->wall, Wall::kYFar);
  EXPECT_NEAR(reading->range_m, 1.0 / std::sin(deg_to_rad(60.0)) - 0.04, 1e-12);
}

TEST(IrRange, MountingPointInsideTheWallGivesNoSample) {
  const Room room{};
  IrConfig c = quadnav::sensors::default_ir_config(IrSensor::kX2);  // 0.04 m behind the CoG
  c.channel = quadnav::sensors::kGp2y0a02yk;
  c.channel.min_range_m = 0.0;
  IrRangeModel ir(IrSensor::kX2, c, room);
  Generator gen = make_generator(1, 3), near_gen = make_generator(1, 9);
  // CoG 3 cm from the x = 0 wall: the sensor would be 1 cm inside it.
  EXPECT_FALSE(ir.sample(0, Vector3d(0.03, 2, -1), Matrix3d::Identity(), gen, near_gen));
  EXPECT_FALSE(quadnav::sensors::ir_true_hit(room, IrSensor::kX2, c.offset_body_m,
                                             Vector3d(0.03, 2, -1), Matrix3d::Identity()));
  const auto hit = quadnav::sensors::ir_true_hit(room, IrSensor::kX2, c.offset_body_m,
                                                 Vector3d(0.05, 2, -1), Matrix3d::Identity());
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 0.01, 1e-15);
}

TEST(IrRange, NoiseOfATickDoesNotDependOnEarlierGating) {
  // Two identical sensors with identical streams: A always in range; B first inside the wall,
  // then too far, then at A's pose. From then on their readings must agree bit for bit, because
  // every due tick draws its normal whether or not it yields a reading.
  const Room room{8.0, 4.0, 4.0, 0.0};
  for (bool fused : {false, true}) {
    IrConfig c = quadnav::sensors::default_ir_config(IrSensor::kX2);  // 0.04 m behind the CoG
    c.fused_pair = fused;
    IrRangeModel a(IrSensor::kX2, c, room), b(IrSensor::kX2, c, room);
    Generator ga = make_generator(6, 4), na = make_generator(6, 10);
    Generator gb = make_generator(6, 4), nb = make_generator(6, 10);
    const Matrix3d I = Matrix3d::Identity();
    const Vector3d pose(fused ? 0.6 : 2.0, 2.0, -1.0);  // fused: the near channel is in use
    int compared = 0;
    for (std::uint64_t t = 0; t < 3'000'000; t += 1000) {
      const Vector3d pose_b = t < 1'000'000 ? Vector3d(0.02, 2.0, -1.0)    // in the wall
                              : t < 2'000'000 ? Vector3d(7.0, 2.0, -1.0)   // 6.96 m: too far
                                              : pose;
      const auto ra = a.sample(t, pose, I, ga, na);
      const auto rb = b.sample(t, pose_b, I, gb, nb);
      if (t < 1'000'000) {
        EXPECT_FALSE(rb);
      }
      if (t >= 2'000'000) {
        ASSERT_EQ(ra.has_value(), rb.has_value());
        if (ra) {
          EXPECT_EQ(ra->range_m, rb->range_m);
          ++compared;
        }
      }
    }
    EXPECT_GT(compared, 20);
  }
}

TEST(IrRange, NoiseStatistics) {
  const Room room{};
  IrConfig c = quadnav::sensors::default_ir_config(IrSensor::kY1);  // sigma 0.1 (App. A-2)
  c.channel.rate_hz = 1000.0;  // many samples quickly
  IrRangeModel ir(IrSensor::kY1, c, room);
  Generator gen = make_generator(8, 5), near_gen = make_generator(8, 11);
  const Matrix3d R = dcm_from_euler(0.05, -0.03, 0.2);
  const Vector3d p(1.5, 1.2, -1.7);
  const double d = quadnav::sensors::ir_true_hit(room, IrSensor::kY1, c.offset_body_m, p, R)->distance_m;
  constexpr int kN = 100000;
  double s1 = 0, s2 = 0;
  for (int k = 0; k < kN; ++k) {
    const auto r = ir.sample(static_cast<std::uint64_t>(k) * 1000, p, R, gen, near_gen);
    ASSERT_TRUE(r);
    s1 += r->range_m - d;
    s2 += (r->range_m - d) * (r->range_m - d);
  }
  const double mean = s1 / kN;
  EXPECT_NEAR(mean, 0.0, 3.0 * 0.1 / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(s2 / kN - mean * mean), 0.1, 3.0 * 0.1 / std::sqrt(2.0 * kN));
}

}  // namespace
