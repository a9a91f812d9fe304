// The ULog writer against our reader (both after the public specification, PX4 docs "ULog File
// Format"): every message type it writes reads back, every base type's value round-trips (float
// fields: the value rounded to float32, exactly), multi-instance subscriptions keep their ids,
// and misuse is refused rather than written.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "quadnav/ulog/px4_export.hpp"
#include "quadnav/ulog/px4_import.hpp"
#include "quadnav/ulog/reader.hpp"
#include "quadnav/ulog/writer.hpp"
#include "ulog_seeds.hpp"

namespace quadnav::ulog {
namespace {

// A topic with every base type the writer takes, scalars and arrays.
const std::vector<FieldSpec> kEveryType = {
    {BaseType::kInt8, "i8"},     {BaseType::kUint8, "u8"},      {BaseType::kInt16, "i16"}, {BaseType::kUint16, "u16"},
    {BaseType::kInt32, "i32"},   {BaseType::kUint32, "u32"},    {BaseType::kInt64, "i64"}, {BaseType::kUint64, "u64"},
    {BaseType::kFloat, "f", 3},  {BaseType::kDouble, "d"},      {BaseType::kBool, "b"}};

std::vector<double> every_type_values(double k) {
  return {-128 + k, 255 - k, -32768 + k, 65535 - k, -2147483648.0 + k, 4294967295.0 - k,
          -9007199254740992.0 + k, 9007199254740992.0 - k,  // +-2^53: what a double carries exactly
          0.1 * k, -1e-30, 3.4e38, 1.0 / 3.0 + k, std::fmod(k, 2.0)};
}

TEST(UlogWriter, EveryMessageAndTypeReadsBack) {
  Writer w(123456789);
  w.define("every", kEveryType);
  w.define("vec", {{BaseType::kFloat, "v", 2}});
  w.info("sys_name", "quadnav");
  EXPECT_THROW(w.info("empty", ""), std::logic_error);  // char[0]: no array (the reader refuses it)
  w.info_int32("time_ref_utc", -7);
  w.parameter("MAV_TYPE", std::int32_t{2});
  w.parameter("GAIN", 0.25f);
  const std::uint16_t every = w.subscribe("every");
  const std::uint16_t vec0 = w.subscribe("vec", 0);
  const std::uint16_t vec3 = w.subscribe("vec", 3);
  EXPECT_EQ(w.value_count("every"), 13u);
  w.log('6', 200, "hello");
  for (int k = 0; k < 3; ++k) {
    const std::vector<double> v = every_type_values(k);
    w.data(every, 1000 + 10 * static_cast<std::uint64_t>(k), v);
    const double a[] = {static_cast<double>(k), std::numeric_limits<double>::quiet_NaN()};
    w.data(vec0, 1001 + 10 * static_cast<std::uint64_t>(k), a);
    const double b[] = {-1.0 * k, 1e-3};
    w.data(vec3, 1002 + 10 * static_cast<std::uint64_t>(k), b);
  }

  const Log log = parse(w.bytes(), "w.ulg");
  EXPECT_EQ(log.version, 1);
  EXPECT_EQ(log.start_time_us, 123456789u);
  EXPECT_TRUE(log.has_flag_bits);
  EXPECT_EQ(log.incompat_flags, (std::array<std::uint8_t, 8>{}));
  EXPECT_TRUE(log.truncations.empty());
  EXPECT_TRUE(log.unknown_messages.empty());
  EXPECT_EQ(log.data_messages, 9u);
  // The flag bits, 2 F, 2 I, 2 P, 3 A, 1 L, 9 D.
  EXPECT_EQ(log.messages, 1u + 2 + 2 + 2 + 3 + 1 + 9);
  ASSERT_TRUE(log.info.contains("sys_name"));
  EXPECT_EQ(log.info.at("sys_name").text(), "quadnav");
  EXPECT_FALSE(log.info.contains("empty"));
  EXPECT_EQ(log.info.at("time_ref_utc").number(), -7.0);
  EXPECT_EQ(log.parameters.at("MAV_TYPE").type, BaseType::kInt32);
  EXPECT_EQ(log.parameters.at("MAV_TYPE").value, 2.0);
  EXPECT_EQ(log.parameters.at("GAIN").type, BaseType::kFloat);
  EXPECT_EQ(log.parameters.at("GAIN").value, 0.25);
  ASSERT_EQ(log.strings.size(), 1u);
  EXPECT_EQ(log.strings[0].level, '6');
  EXPECT_EQ(log.strings[0].time_us, 200u);
  EXPECT_EQ(log.strings[0].text, "hello");

  const Subscription* e = log.find("every");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->msg_id, every);
  ASSERT_EQ(e->size(), 3u);
  // The timestamp first, then the fields in order: the layout a PX4 topic has.
  ASSERT_EQ(e->layout.fields.size(), kEveryType.size() + 1);
  EXPECT_EQ(e->layout.fields[0].name, "timestamp");
  EXPECT_EQ(e->layout.fields[0].type, BaseType::kUint64);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(e->time_us[i], 1000 + 10 * i);
    const auto d = log.data(*e, i);
    const std::vector<double> want = every_type_values(static_cast<double>(i));
    std::size_t k = 0;
    for (const FieldSpec& f : kEveryType) {
      const Field* field = e->layout.find(f.name);
      ASSERT_NE(field, nullptr) << f.name;
      ASSERT_EQ(field->type, f.type) << f.name;
      ASSERT_EQ(field->count, f.count()) << f.name;
      for (std::uint32_t j = 0; j < f.count(); ++j, ++k) {
        const double expect = f.type == BaseType::kFloat ? static_cast<double>(static_cast<float>(want[k])) : want[k];
        EXPECT_EQ(read_number(d, *field, j), expect) << f.name << "[" << j << "] message " << i;
      }
    }
    EXPECT_EQ(read_unsigned(d, *e->layout.find("u64")), static_cast<std::uint64_t>(want[7]));
  }
  // Two instances of one format: their own msg_id, multi_id and data.
  const std::vector<const Subscription*> vecs = log.instances("vec");
  ASSERT_EQ(vecs.size(), 2u);
  const Subscription* v3 = log.find("vec", 3);
  ASSERT_NE(v3, nullptr);
  EXPECT_EQ(v3->msg_id, vec3);
  EXPECT_EQ(log.find("vec", 0)->msg_id, vec0);
  ASSERT_EQ(v3->size(), 3u);
  EXPECT_EQ(read_number(log.data(*v3, 2), *v3->layout.find("v"), 0), -2.0);
  EXPECT_EQ(read_number(log.data(*v3, 2), *v3->layout.find("v"), 1), static_cast<double>(1e-3f));
  EXPECT_TRUE(std::isnan(read_number(log.data(*log.find("vec", 0), 1), *v3->layout.find("v"), 1)));
}

TEST(UlogWriter, MisuseIsRefusedNotWritten) {
  Writer w(1);
  w.define("t", {{BaseType::kFloat, "a"}});
  EXPECT_THROW(w.define("t", {{BaseType::kFloat, "a"}}), std::logic_error);       // twice
  EXPECT_THROW(w.define("bad name", {{BaseType::kFloat, "a"}}), std::logic_error);  // not an identifier
  EXPECT_THROW(w.define("u", {{BaseType::kFloat, "a.b"}}), std::logic_error);
  EXPECT_THROW(w.define("u", {{BaseType::kFloat, "timestamp"}}), std::logic_error);  // the writer adds it
  EXPECT_THROW(w.define("u", {{BaseType::kFloat, "_padding0"}}), std::logic_error);
  EXPECT_THROW(w.define("big", {{BaseType::kDouble, "a", 9000}}), std::logic_error);  // > 65535 bytes
  EXPECT_THROW(w.subscribe("nope"), std::logic_error);
  const std::uint16_t id = w.subscribe("t");
  EXPECT_THROW(w.define("late", {{BaseType::kFloat, "a"}}), std::logic_error);  // after the data began
  EXPECT_THROW(w.info("late", "x"), std::logic_error);
  EXPECT_THROW(w.parameter("LATE", std::int32_t{1}), std::logic_error);
  const double two[] = {1.0, 2.0};
  EXPECT_THROW(w.data(id, 5, two), std::logic_error);  // two values for one field
  EXPECT_THROW(w.data(7, 5, std::span<const double>(two, 1)), std::logic_error);
  EXPECT_THROW(w.log('9', 5, "x"), std::logic_error);

  Writer ints(1);
  ints.define("i", {{BaseType::kUint8, "u"}, {BaseType::kBool, "b"}});
  const std::uint16_t i = ints.subscribe("i");
  for (const auto& bad : std::vector<std::array<double, 2>>{{256, 0}, {-1, 0}, {1.5, 0}, {std::nan(""), 0}, {0, 2}}) {
    EXPECT_THROW(ints.data(i, 5, bad), std::logic_error) << bad[0] << " " << bad[1];
  }
  // Nothing of the refused messages was written: the log reads with no data.
  EXPECT_EQ(parse(ints.bytes(), "i.ulg").data_messages, 0u);
}

TEST(UlogWriter, WritesThroughAnAtomicFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("quadnav_ulog_writer_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Writer w(5);
  w.define("t", {{BaseType::kFloat, "a"}});
  const double a[] = {1.0};
  w.data(w.subscribe("t"), 6, a);
  w.write_file((dir / "x.ulg").string());
  const Log log = read_file((dir / "x.ulg").string());
  EXPECT_EQ(log.data_messages, 1u);
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename(), "x.ulg");  // no temporary left beside it
  }
  std::filesystem::remove_all(dir);
}

// The export's small run (ulog_seeds.hpp, written_seed) imported back: the import inverts every
// conversion of the export (gauss <-> uT, the relative time of the accelerometer, PX4 time <->
// t_s), to float32 (a relative 2^-24).
TEST(UlogExport, WrittenRunImportsBackToItsValues) {
  const Import imp = import_px4(parse(testing::written_seed(), "written.ulg"));
  EXPECT_EQ(imp.time_origin_us, kDefaultTimeOrigin_us);
  ASSERT_EQ(imp.sensors.size(), 3u);
  const auto near = [](double got, double want) { return std::abs(got - want) <= 6e-8 * std::max(1.0, std::abs(want)); };
  const double gyro_x[] = {0.01, 0.011, 0.012}, acc_z[] = {-9.8, -9.81, -9.82};
  for (std::size_t k = 0; k < 3; ++k) {
    const records::SensorSample& r = imp.sensors[k];
    EXPECT_EQ(r.time_us, 10'000 * k);
    ASSERT_TRUE(r.gyro_rad_s && r.acc_m_s2);
    EXPECT_TRUE(near((*r.gyro_rad_s)(0), gyro_x[k])) << k;
    EXPECT_TRUE(near((*r.acc_m_s2)(2), acc_z[k])) << k;
  }
  // The magnetometer in uT: written in gauss (/100), read back x 100.
  ASSERT_TRUE(imp.sensors[0].mag && imp.sensors[2].mag);
  EXPECT_FALSE(imp.sensors[1].mag);
  EXPECT_TRUE(near((*imp.sensors[0].mag)(2), 45.0));
  EXPECT_TRUE(near((*imp.sensors[2].mag)(0), 21.0));
  EXPECT_EQ(imp.sensor_columns.mag_unit, "uT");
  // The downward ranger is Z1 (X1, forward, is not imported); no range in the metadata: [0, 1000].
  EXPECT_FALSE(imp.sensors[0].ir_m[4]);
  ASSERT_TRUE(imp.sensors[1].ir_m[4] && imp.sensors[2].ir_m[4]);
  EXPECT_TRUE(near(*imp.sensors[1].ir_m[4], 1.2));
  // The estimate as the reference: the third row's position is not valid (position_valid 0).
  ASSERT_EQ(imp.reference.size(), 3u);
  EXPECT_EQ(imp.reference[0].time_us, 5000u);
  ASSERT_TRUE(imp.reference[1].position_ned_m);
  EXPECT_TRUE(near((*imp.reference[1].position_ned_m)(1), 2.1));
  EXPECT_FALSE(imp.reference[2].position_ned_m);
  ASSERT_TRUE(imp.reference[2].euler_rad);
  EXPECT_NEAR((*imp.reference[2].euler_rad)(2), 0.32, 1e-6);
}

// Every PX4 topic the export writes has PX4's own field names and types: each field is in the
// format of the same topic in PX4's SITL log of ../shared/data/px4/ (PX4 1.14-era definitions),
// with the same type and array length, so that PlotJuggler's and Flight Review's paths
// (sensor_combined/gyro_rad.00, vehicle_local_position/x, ...) find them. PX4 has more fields;
// the export leaves out what a quadnav run does not know.
TEST(UlogExport, Px4TopicsHavePx4sFieldNamesAndTypes) {
  namespace fs = std::filesystem;
  const std::string sitl = std::string(QUADNAV_DATA_DIR) + "/px4/sample_logging_tagged_and_default_params.ulg";
  if (!fs::exists(sitl)) GTEST_SKIP() << sitl << " not found";
  const Log px4 = read_file(sitl);
  const fs::path dir = fs::temp_directory_path() / ("quadnav_export_fields_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "truth.csv") << "t_s,x_m,y_m,z_m,phi_rad,theta_rad,psi_rad,vn_m_s,ve_m_s,vd_m_s\n0.01,1,2,-1,0,0,0.5,0.1,0,0\n";
  std::ofstream(dir / "commands.csv") << "t_s,omega_cmd_1_rad_s,omega_cmd_2_rad_s,omega_cmd_3_rad_s,omega_cmd_4_rad_s,"
                                         "x_d_m,y_d_m,z_d_m,psi_d_rad,phi_d_rad,theta_d_rad\n0.01,300,301,302,303,1,2,-1,0,0.1,0\n";
  std::ofstream(dir / "sensors.csv") << "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,"
                                        "mag_x_uT,mag_y_uT,mag_z_uT,ir_z1_m\n0.01,0,0,0,0,0,-9.8,20,1,45,1.5\n";
  std::ofstream(dir / "estimate.csv") << "t_s,x_m,y_m,z_m,u_m_s,v_m_s,w_m_s,phi_rad,theta_rad,psi_rad\n0.01,1,2,-1,0,0,0,0,0,0.5\n";
  ExportSources src;
  for (const char* f : {"sensors", "estimate", "truth", "commands"}) {
    std::string& path = f[0] == 's' ? src.sensors : f[0] == 'e' ? src.estimate : f[0] == 't' ? src.truth : src.commands;
    path = (dir / (std::string(f) + ".csv")).string();
  }
  src.software = "0.1.0";
  src.description = "fields";
  const Export e = export_px4(src);
  fs::remove_all(dir);
  const Log log = parse(e.bytes, "fields.ulg");
  std::size_t px4_topics = 0;
  for (const Subscription& s : log.subscriptions) {
    if (s.name.starts_with("quadnav_")) continue;  // quadnav's own topics
    const auto theirs = px4.formats.find(s.name);  // its format definition ('F'), logged or not
    ASSERT_NE(theirs, px4.formats.end()) << s.name << " is not a format of PX4's log";
    ++px4_topics;
    for (const Field& f : s.layout.fields) {
      const auto g = std::find_if(theirs->second.fields.begin(), theirs->second.fields.end(),
                                  [&](const FieldDef& d) { return d.name == f.name; });
      ASSERT_NE(g, theirs->second.fields.end()) << s.name << "." << f.name << " is not a field of PX4's " << s.name;
      EXPECT_EQ(base_name(f.type), g->type) << s.name << "." << f.name;
      EXPECT_EQ(f.array ? f.count : 0u, g->array_length) << s.name << "." << f.name;
    }
  }
  // sensor_combined, vehicle_magnetometer, distance_sensor, vehicle_attitude, vehicle_local_position,
  // their two _groundtruth twins, actuator_outputs, vehicle_local_position_setpoint, vehicle_attitude_setpoint.
  EXPECT_EQ(px4_topics, 10u);
}

}  // namespace
}  // namespace quadnav::ulog
