// The rangers along a recorded trajectory (sensors::sense_along, `quadnav sense`): the exact ray
// at the interpolated pose plus the channel's noise, readings on the log's rows, the log's column
// replaced, gaps without a pose that do not shift the noise of later ticks, one seed one output.

#include "quadnav/sensors/sense.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::sensors {
namespace {

constexpr std::uint64_t kRowUs = 5000;  // the log's rows at 200 Hz

// A reference from 0 to 2 s every 10 ms: moving along x at 0.5 m/s, yawing at 0.2 rad/s, level,
// 1.5 m above the floor of the 4 x 4 x 4 m room.
records::ReferenceLog moving_reference() {
  records::ReferenceLog ref;
  ref.file = "reference.csv";
  for (std::uint64_t t = 0; t <= 2'000'000; t += 10'000) {
    records::ReferenceRow r;
    r.time_us = t;
    const double ts = static_cast<double>(t) * 1e-6;
    r.position_ned_m = Eigen::Vector3d(1.0 + 0.5 * ts, 2.0, -1.5);
    r.q_ned_body = Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * ts, Eigen::Vector3d::UnitZ()));
    ref.rows.push_back(r);
  }
  return ref;
}

records::SensorLog imu_log() {
  records::SensorLog log;
  log.file = "sensors.csv";
  log.columns.ir = {};
  for (std::uint64_t t = 0; t <= 2'000'000; t += kRowUs) {
    records::SensorSample s;
    s.time_us = t;
    s.gyro_rad_s = Eigen::Vector3d(0.0, 0.0, 0.2);
    s.acc_m_s2 = Eigen::Vector3d(0.0, 0.0, -9.81);
    if (t % 20'000 == 0) s.ir_m[4] = 99.0;  // a Z1 column the sensed one replaces
    log.rows.push_back(s);
  }
  log.columns.ir[4] = true;
  return log;
}

SenseConfig config(double sigma) {
  SenseConfig c;
  for (IrConfig& ir : c.sensors.ir) {
    ir.channel.noise_sigma_m = sigma;
    ir.near_channel.noise_sigma_m = sigma;
  }
  c.seed = 7;
  return c;
}

TEST(Sense, NoiseFreeReadingsAreTheExactRayAtTheInterpolatedPose) {
  const records::ReferenceLog ref = moving_reference();
  const records::SensorLog log = imu_log();
  const SenseConfig cfg = config(0.0);
  const SenseResult out = sense_along(ref, cfg, &log, nullptr);
  ASSERT_EQ(out.log.rows.size(), log.rows.size());
  EXPECT_EQ(out.meta.room->x_room_m, cfg.sensors.room.x_room_m);
  int checked = 0;
  for (const records::SensorSample& r : out.log.rows) {
    EXPECT_EQ(r.gyro_rad_s, Eigen::Vector3d(0.0, 0.0, 0.2));  // the log's IMU is kept
    for (int s = 0; s < math::kIrSensorCount; ++s) {
      const auto& v = r.ir_m[static_cast<std::size_t>(s)];
      if (!v) continue;
      // A 70-Hz tick lands on the first 200-Hz row at or after it: the pose of that tick is at
      // most one row earlier. The exact range at the row's time is within the motion of 5 ms.
      const double ts = static_cast<double>(r.time_us) * 1e-6;
      const Eigen::Vector3d p(1.0 + 0.5 * ts, 2.0, -1.5);
      const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2 * ts, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const auto sensor = static_cast<math::IrSensor>(s);
      const auto hit = ir_true_hit(cfg.sensors.room, sensor, cfg.sensors.ir[static_cast<std::size_t>(s)].offset_body_m, p, R);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR(*v, hit->distance_m, 0.01) << "sensor " << s << " at " << r.time_us;
      EXPECT_NE(*v, 99.0);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  // Z1's old cells were all replaced: 101 of them, every 20 ms.
  ASSERT_TRUE(out.counts[4].has_value());
  EXPECT_EQ(out.counts[4]->replaced, 101u);
  EXPECT_TRUE(out.meta.ir[4].has_value());
  EXPECT_EQ(out.meta.ir[4]->type, "GP2Y0A700K0F+GP2Y0A02YK");
}

TEST(Sense, ReadingsScatterWithTheChannelNoiseAndOneSeedGivesOneOutput) {
  const records::ReferenceLog ref = moving_reference();
  const records::SensorLog log = imu_log();
  const SenseResult exact = sense_along(ref, config(0.0), &log, nullptr);
  const SenseResult noisy = sense_along(ref, config(0.1), &log, nullptr);
  const SenseResult again = sense_along(ref, config(0.1), &log, nullptr);
  SenseConfig other_seed = config(0.1);
  other_seed.seed = 8;
  const SenseResult other = sense_along(ref, other_seed, &log, nullptr);
  double sum = 0.0, sum_sq = 0.0;
  int n = 0, differ = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    EXPECT_EQ(noisy.log.rows[k], again.log.rows[k]) << "row " << k;
    for (std::size_t s = 0; s < 6; ++s) {
      const auto& a = exact.log.rows[k].ir_m[s];
      const auto& b = noisy.log.rows[k].ir_m[s];
      ASSERT_EQ(a.has_value(), b.has_value());
      if (!a) continue;
      const double d = *b - *a;
      sum += d;
      sum_sq += d * d;
      ++n;
      if (other.log.rows[k].ir_m[s] != b) ++differ;
    }
  }
  ASSERT_GT(n, 500);
  const double mean = sum / n, sigma = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4.0 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(sigma, 0.1, 0.01);
  EXPECT_GT(differ, n * 9 / 10);  // another seed, other noise
}

TEST(Sense, AGapInTheReferenceGivesNoReadingsThereAndDoesNotShiftTheNoiseAfterIt) {
  const records::ReferenceLog full = moving_reference();
  records::ReferenceLog gappy = full;
  // The optical system loses the body from 0.8 to 1.2 s: rows there without a pose.
  for (records::ReferenceRow& r : gappy.rows) {
    if (r.time_us > 800'000 && r.time_us < 1'200'000) r.position_ned_m.reset();
  }
  const records::SensorLog log = imu_log();
  const SenseResult a = sense_along(full, config(0.1), &log, nullptr);
  const SenseResult b = sense_along(gappy, config(0.1), &log, nullptr);
  for (std::size_t s = 0; s < 6; ++s) {
    ASSERT_TRUE(b.counts[s].has_value());
    EXPECT_GT(b.counts[s]->no_pose, 25u);  // 0.4 s of 70-Hz ticks: 27 or 28
    EXPECT_EQ(a.counts[s]->no_pose, 0u);
  }
  int after = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const std::uint64_t t = log.rows[k].time_us;
    for (std::size_t s = 0; s < 6; ++s) {
      if (t > 800'000 + kRowUs && t < 1'200'000) {
        EXPECT_FALSE(b.log.rows[k].ir_m[s].has_value()) << "t " << t;
      } else if (t > 1'200'000 + kRowUs) {
        EXPECT_EQ(a.log.rows[k].ir_m[s], b.log.rows[k].ir_m[s]) << "t " << t << " sensor " << s;
        after += a.log.rows[k].ir_m[s] ? 1 : 0;
      }
    }
  }
  EXPECT_GT(after, 250);
}

TEST(Sense, OnlyTheMaskedRangersAreSensedAndBadInputIsRefused) {
  const records::ReferenceLog ref = moving_reference();
  const records::SensorLog log = imu_log();
  SenseConfig cfg = config(0.1);
  cfg.ir_mask = 0x01;  // X1
  const SenseResult out = sense_along(ref, cfg, &log, nullptr);
  EXPECT_TRUE(out.counts[0].has_value());
  for (std::size_t s = 1; s < 6; ++s) EXPECT_FALSE(out.counts[s].has_value());
  // The log's Z1 column stays as it was.
  EXPECT_EQ(out.log.rows[0].ir_m[4], std::optional<double>(99.0));
  EXPECT_FALSE(out.log.columns.ir[1]);

  cfg.ir_mask = 0;
  EXPECT_THROW(sense_along(ref, cfg, &log, nullptr), std::invalid_argument);
  EXPECT_THROW(sense_along(ref, config(0.1), nullptr, nullptr), std::invalid_argument);
  records::ReferenceLog attitude_only = ref;
  for (records::ReferenceRow& r : attitude_only.rows) r.position_ned_m.reset();
  EXPECT_THROW(sense_along(attitude_only, config(0.1), &log, nullptr), io::InputError);
}

}  // namespace
}  // namespace quadnav::sensors
