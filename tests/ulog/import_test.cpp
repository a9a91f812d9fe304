// The import of a PX4 log as a quadnav log: a hand-built log that exercises every rule (relative
// times, repeated magnetometer readings, the downward distance sensor, validity flags, unit
// quaternions, times going back), and the two logs of ../shared/data/px4/ (a real 69-s flight and
// a SITL log with vehicle_magnetometer and two sensor_mag instances; README there).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/ulog/px4_import.hpp"
#include "ulog_bytes.hpp"
#include "ulog_seeds.hpp"

namespace quadnav::ulog {
namespace {

using testing::UlogBytes;
using testing::px4_like;
using B = UlogBytes;

std::string px4_file(const char* name) { return std::string(QUADNAV_DATA_DIR) + "/px4/" + name; }

const StreamCount& stream(const Import& imp, const std::string& role) {
  for (const StreamCount& c : imp.streams) {
    if (c.role == role) return c;
  }
  ADD_FAILURE() << "no stream " << role;
  static const StreamCount none;
  return none;
}

TEST(UlogImport, HandBuiltLogFollowsEveryRule) {
  const Import imp = import_px4(parse(px4_like().str(), "px4.ulg"));
  // t = 0 is the earliest sample imported: the first magnetometer reading at 10000 - 500 us.
  EXPECT_EQ(imp.time_origin_us, 9500u);
  EXPECT_EQ(imp.meta.source.time_origin_us, 9500u);

  // Each stream is checked against its own last sample written.
  const StreamCount& gyro = stream(imp, "gyro");
  EXPECT_EQ(gyro.messages, 5u);
  EXPECT_EQ(gyro.written, 3u);  // 10000, 14000, 18000
  EXPECT_EQ(gyro.time_not_increasing, 1u);  // 17000
  EXPECT_EQ(gyro.non_finite, 1u);
  const StreamCount& acc = stream(imp, "accelerometer");
  EXPECT_EQ(acc.written, 4u);  // 10000, 14100, 17000, 22000
  EXPECT_EQ(acc.invalid, 1u);  // RELATIVE_TIMESTAMP_INVALID
  const StreamCount& mag = stream(imp, "magnetometer");
  EXPECT_EQ(mag.topic, "sensor_combined");
  EXPECT_EQ(mag.written, 3u);   // 9500, 17000, 22000
  EXPECT_EQ(mag.repeated, 2u);  // 9500 and 17000 again
  EXPECT_EQ(mag.rejected(), 0u);
  const StreamCount& z1 = stream(imp, "ir_z1");
  EXPECT_EQ(z1.topic, "distance_sensor[1]");
  EXPECT_EQ(z1.written, 2u);
  EXPECT_EQ(z1.beyond_limit, 1u);
  EXPECT_EQ(stream(imp, "attitude").invalid, 1u);
  EXPECT_EQ(stream(imp, "attitude").written, 2u);
  EXPECT_EQ(stream(imp, "position").written, 1u);
  EXPECT_EQ(stream(imp, "position").invalid, 1u);
  EXPECT_EQ(stream(imp, "velocity").written, 1u);
  for (const StreamCount& c : imp.streams) {
    EXPECT_EQ(c.written + c.repeated + c.rejected(), c.messages) << c.role;  // one outcome a message
  }
  EXPECT_EQ(imp.unused_topics, (std::vector<std::string>{"distance_sensor", "cpuload"}));
  EXPECT_EQ(imp.log.dropouts, 1u);
  EXPECT_EQ(imp.log.dropout_ms, 20u);

  // Rows: one per time, groups merged; the magnetometer in uT.
  ASSERT_FALSE(imp.sensors.empty());
  const records::SensorSample& first = imp.sensors.front();
  EXPECT_EQ(first.time_us, 0u);
  ASSERT_TRUE(first.mag);
  EXPECT_NEAR(first.mag->x(), 20.0, 1e-5);  // 0.2 G
  EXPECT_NEAR(first.mag->z(), 50.0, 1e-5);
  EXPECT_FALSE(first.gyro_rad_s);
  const records::SensorSample& second = imp.sensors[1];
  EXPECT_EQ(second.time_us, 500u);
  ASSERT_TRUE(second.gyro_rad_s && second.acc_m_s2);
  EXPECT_NEAR(second.acc_m_s2->z(), -9.8, 1e-6);
  bool z1_seen = false;
  for (const records::SensorSample& r : imp.sensors) {
    if (r.ir_m[static_cast<std::size_t>(math::IrSensor::kZ1)]) {
      EXPECT_EQ(r.time_us, 12500u - 9500u);
      EXPECT_NEAR(*r.ir_m[static_cast<std::size_t>(math::IrSensor::kZ1)], 1.5, 1e-6);
      z1_seen = true;
      break;
    }
  }
  EXPECT_TRUE(z1_seen);
  for (std::size_t i = 1; i < imp.sensors.size(); ++i) EXPECT_GT(imp.sensors[i].time_us, imp.sensors[i - 1].time_us);

  // The columns and metadata say what the rows hold.
  EXPECT_EQ(imp.sensor_columns.mag_unit, "uT");
  EXPECT_TRUE(imp.sensor_columns.ir[static_cast<std::size_t>(math::IrSensor::kZ1)]);
  ASSERT_TRUE(imp.meta.magnetometer);
  EXPECT_FALSE(imp.meta.magnetometer->normalised);
  const auto& ir = imp.meta.ir[static_cast<std::size_t>(math::IrSensor::kZ1)];
  ASSERT_TRUE(ir);
  EXPECT_NEAR(ir->min_range_m, 0.1, 1e-6);
  EXPECT_NEAR(ir->max_range_m, 4.0, 1e-6);
  EXPECT_NEAR(ir->rate_hz, 1e6 / 8000.0, 1e-9);
  EXPECT_EQ(ir->type, "PX4 distance_sensor (laser)");
  EXPECT_EQ(imp.meta.source.system, "PX4");
  EXPECT_EQ(imp.meta.source.hardware, "TEST_BRD");
  EXPECT_EQ(imp.meta.source.software, "abc1234");

  // The reference: the unit quaternions, with their Euler angles; the valid position.
  ASSERT_EQ(imp.reference.size(), 4u);  // 11000, 12000, 16000, 19000
  EXPECT_EQ(imp.reference[0].time_us, 1500u);
  ASSERT_TRUE(imp.reference[3].q_ned_body && imp.reference[3].euler_rad);
  EXPECT_NEAR(imp.reference[3].euler_rad->z(), 0.5, 1e-6);
  ASSERT_TRUE(imp.reference[1].position_ned_m);
  EXPECT_FALSE(imp.reference[1].velocity_ned_m_s);
  EXPECT_NEAR(imp.reference[1].position_ned_m->x(), 1.0, 1e-6);
  EXPECT_FALSE(imp.reference[2].position_ned_m);
  ASSERT_TRUE(imp.reference[2].velocity_ned_m_s);
  EXPECT_NEAR(imp.reference[2].velocity_ned_m_s->z(), 0.3, 1e-6);
  EXPECT_TRUE(imp.reference_columns.position && imp.reference_columns.velocity_ned && imp.reference_columns.quaternion);
  EXPECT_FALSE(imp.reference_columns.gyro_bias);
}

TEST(UlogImport, WithoutSensorCombinedIsAnInputErrorNamingTheTopics) {
  UlogBytes b;
  b.format("cpuload:uint64_t timestamp;float load;");
  b.add(0, 0, "cpuload");
  b.data(0, B::le(std::uint64_t{1}) + B::le(0.5f));
  try {
    import_px4(parse(b.str(), "x.ulg"));
    FAIL() << "imported";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "x.ulg");
    EXPECT_EQ(e.key(), "sensor_combined");
    EXPECT_NE(std::string(e.what()).find("topics with data: cpuload"), std::string::npos) << e.what();
  }
}

class UlogSample : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(px4_file("sample.ulg"))) GTEST_SKIP() << px4_file("sample.ulg") << " not found";
  }
};

// The mean and the spread of |v| over the rows in [from_s, to_s) that have `v`.
template <class Get>
std::pair<double, double> norm_stats(const Import& imp, double from_s, double to_s, Get get) {
  double sum = 0.0, sq = 0.0;
  int n = 0;
  for (const records::SensorSample& r : imp.sensors) {
    const double t = math::to_seconds(r.time_us);
    const auto v = get(r);
    if (t < from_s || t >= to_s || !v) continue;
    sum += v->norm();
    sq += v->squaredNorm();
    ++n;
  }
  const double mean = sum / n;
  return {mean, std::sqrt(std::max(0.0, sq / n - mean * mean))};
}

TEST_F(UlogSample, RealFlightImportsWithItsRatesAndUnits) {
  const Import imp = import_px4(read_file(px4_file("sample.ulg")));
  EXPECT_EQ(imp.log.version, 0);
  EXPECT_EQ(stream(imp, "gyro").written, 17070u);
  EXPECT_EQ(stream(imp, "gyro").rejected(), 0u);
  EXPECT_EQ(stream(imp, "accelerometer").written, 17070u);
  EXPECT_EQ(stream(imp, "magnetometer").topic, "sensor_combined");
  EXPECT_GT(stream(imp, "magnetometer").written, 6000u);  // ~96 Hz, repeated in between
  EXPECT_EQ(stream(imp, "attitude").written, 6461u);
  EXPECT_EQ(stream(imp, "position").written, 0u);  // xy_valid never set: no GPS, no flow
  EXPECT_EQ(stream(imp, "position").invalid, 678u);
  EXPECT_EQ(imp.log.dropouts, 4u);
  EXPECT_EQ(imp.log.dropout_ms, 119u);
  EXPECT_TRUE(imp.log.truncations.empty());
  ASSERT_TRUE(imp.meta.gyro.rate_hz && imp.meta.magnetometer && imp.meta.magnetometer->rate_hz);
  EXPECT_NEAR(*imp.meta.gyro.rate_hz, 250.0, 1.0);
  EXPECT_NEAR(*imp.meta.magnetometer->rate_hz, 96.0, 5.0);
  const double duration_s = math::to_seconds(imp.sensors.back().time_us);
  EXPECT_GT(duration_s, 60.0);
  EXPECT_LT(duration_s, 80.0);

  // On the ground in the first second: |f| = g, the gyro still, the field of the Earth (~0.48 G).
  const auto [acc, acc_sd] = norm_stats(imp, 0.0, 1.0, [](const auto& r) { return r.acc_m_s2; });
  EXPECT_NEAR(acc, 9.81, 0.2);
  EXPECT_LT(acc_sd, 0.1);
  const auto [gyro, gyro_sd] = norm_stats(imp, 0.0, 1.0, [](const auto& r) { return r.gyro_rad_s; });
  EXPECT_LT(gyro, 0.02);
  const auto [mag, mag_sd] = norm_stats(imp, 0.0, 1.0, [](const auto& r) { return r.mag; });
  EXPECT_GT(mag, 25.0);  // uT: the Earth's field is 25-65 uT
  EXPECT_LT(mag, 65.0);
  EXPECT_LT(mag_sd, 0.05 * mag);
  // Over the whole flight the magnetometer keeps its norm within 20 % (no gauss/uT mix-up).
  const auto [mag_all, mag_all_sd] = norm_stats(imp, 0.0, 1e9, [](const auto& r) { return r.mag; });
  EXPECT_LT(mag_all_sd, 0.2 * mag_all);
  (void)gyro_sd;

  // PX4's attitude: unit quaternions, at rest level within a few degrees.
  ASSERT_EQ(imp.reference.size(), 6461u);
  for (const records::ReferenceRow& r : imp.reference) {
    ASSERT_TRUE(r.q_ned_body);
    EXPECT_NEAR(r.q_ned_body->norm(), 1.0, 1e-12);
  }
  EXPECT_LT(std::abs(imp.reference.front().euler_rad->x()), 0.2);
  EXPECT_EQ(imp.meta.source.system, "PX4");
  EXPECT_EQ(imp.meta.source.hardware, "AUAV_X21");
  EXPECT_EQ(imp.meta.source.software, "fd483321a5cf50ead91164356d15aa474643aa73");
  // This log's attitude is the complementary filter's, not EKF2's.
  EXPECT_NE(imp.meta.source.description.find("PX4's estimate by attitude_estimator_q (SYS_MC_EST_GROUP 1"),
            std::string::npos)
      << imp.meta.source.description;
}

TEST_F(UlogSample, MetadataAndFilesRoundTrip) {
  const Import imp = import_px4(read_file(px4_file("sample.ulg")));
  const auto dir = std::filesystem::temp_directory_path() / ("quadnav_ulog_import_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_import(imp, dir.string());
  const records::LogMetadata m = records::read_metadata((dir / "meta.yaml").string());
  EXPECT_EQ(m.source.tool, "quadnav import ulog");
  EXPECT_EQ(m.source.time_origin_us, imp.time_origin_us);
  EXPECT_EQ(m.source.hardware, "AUAV_X21");
  ASSERT_TRUE(m.magnetometer);
  EXPECT_EQ(m.magnetometer->unit, "uT");
  EXPECT_NE(m.source.description.find("magnetometer_ga [gauss] x 100 -> uT"), std::string::npos);
  const records::SensorLog log = records::read_sensor_log((dir / "sensors.csv").string());
  EXPECT_EQ(log.rows.size(), imp.sensors.size());
  EXPECT_TRUE(log.skipped.empty());
  EXPECT_EQ(log.columns.mag_unit, "uT");
  EXPECT_EQ(log.rows[100], [&] {
    records::SensorSample s = imp.sensors[100];
    s.line = 102;
    return s;
  }());  // bit for bit
  const records::ReferenceLog ref = records::read_reference_log((dir / "reference.csv").string());
  EXPECT_EQ(ref.rows.size(), imp.reference.size());
  EXPECT_TRUE(ref.skipped.empty());
  EXPECT_TRUE(std::filesystem::exists(dir / "import.json"));
  std::filesystem::remove_all(dir);
}

class UlogSitl : public ::testing::Test {
 protected:
  static std::string file() { return px4_file("sample_logging_tagged_and_default_params.ulg"); }
  void SetUp() override {
    if (!std::filesystem::exists(file())) GTEST_SKIP() << file() << " not found";
  }
};

TEST_F(UlogSitl, VehicleMagnetometerByDefaultAndEitherSensorMagOnRequest) {
  const Log log = read_file(file());
  EXPECT_TRUE(log.has_flag_bits);
  EXPECT_EQ(log.compat_flags[0] & 1, 1);  // default parameters
  EXPECT_EQ(log.default_parameters.size(), 44u);
  std::size_t tagged = 0;
  for (const LoggedString& s : log.strings) tagged += s.tag ? 1 : 0;
  EXPECT_EQ(tagged, 3u);
  EXPECT_EQ(log.instances("sensor_mag").size(), 2u);

  const Import imp = import_px4(log);
  EXPECT_EQ(stream(imp, "magnetometer").topic, "vehicle_magnetometer");
  EXPECT_EQ(stream(imp, "magnetometer").written, 159u);
  EXPECT_EQ(stream(imp, "gyro").written, 2028u);
  EXPECT_NEAR(*imp.meta.gyro.rate_hz, 250.0, 1.0);  // 188 Hz on average: SITL's scheduling
  const auto [acc, acc_sd] = norm_stats(imp, 0.0, 1.0, [](const auto& r) { return r.acc_m_s2; });
  EXPECT_NEAR(acc, 9.81, 0.2);
  const auto [mag, mag_sd] = norm_stats(imp, 0.0, 1e9, [](const auto& r) { return r.mag; });
  EXPECT_GT(mag, 25.0);
  EXPECT_LT(mag, 65.0);
  for (const records::ReferenceRow& r : imp.reference) {
    ASSERT_TRUE(r.q_ned_body);
    EXPECT_NEAR(r.q_ned_body->norm(), 1.0, 1e-12);
  }
  (void)acc_sd;
  (void)mag_sd;

  EXPECT_NE(imp.meta.source.description.find("PX4's estimate by EKF2 (SYS_MC_EST_GROUP 2)"), std::string::npos);
  bool declination = false;
  for (const std::string& n : imp.notes) declination = declination || n.find("EKF2_MAG_DECL = 2.9814 deg") != std::string::npos;
  EXPECT_TRUE(declination);

  ImportOptions second;
  second.mag_topic = MagTopic::kSensorMag;
  second.mag_instance = 1;
  const Import imp1 = import_px4(log, second);
  EXPECT_EQ(stream(imp1, "magnetometer").topic, "sensor_mag[1]");
  EXPECT_EQ(stream(imp1, "magnetometer").written, 11u);
  EXPECT_NE(imp1.meta.source.description.find("sensor_mag[1].x,y,z [gauss] x 100 -> uT"), std::string::npos);

  second.mag_instance = 2;
  try {
    import_px4(log, second);
    FAIL() << "imported instance 2";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.key(), "--mag-instance");
    EXPECT_NE(std::string(e.what()).find("sensor_mag instance 2 is not in the log (its instances: 0 (11 messages), 1 (11 "
                                         "messages))"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace quadnav::ulog
