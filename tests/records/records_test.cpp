// The records' writers and readers round-trip, and the log metadata's format, path rule and errors.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/estimate_csv.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace quadnav::records {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadnav_records_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}


TEST(SensorCsv, WriterAndReaderRoundTripEveryValueExactly) {
  const fs::path d = temp_dir("sensors");
  SensorColumns cols;
  cols.mag_unit = "uT";
  cols.ir = {true, false, false, false, true, false};
  std::vector<SensorSample> in;
  for (int k = 0; k < 50; ++k) {
    SensorSample s;
    s.time_us = 3500 * static_cast<std::uint64_t>(k) + 7;
    if (k % 2 == 0) s.gyro_rad_s = Eigen::Vector3d(0.1 * k, -1.0 / 3.0, 1e-17 * k);
    if (k % 3 == 0) s.acc_m_s2 = Eigen::Vector3d(0.0, 9.806 / 7.0, -9.806);
    if (k % 5 == 0) s.mag = Eigen::Vector3d(20.0, -3.5, 40.0 + k);
    if (k % 4 == 0) s.ir_m[0] = 1.0 + 0.01 * k;
    if (k % 7 == 0) s.ir_m[4] = 0.25;
    s.ir_m[1] = 2.0;  // not a column of this log: not written
    if (!s.gyro_rad_s) s.gyro_rad_s = Eigen::Vector3d(0, 0, 0);
    in.push_back(s);
  }
  {
    SensorCsvWriter w((d / "sensors.csv").string(), cols);
    for (const auto& s : in) w.write(s);
    w.commit();
  }
  const SensorLog log = read_sensor_log((d / "sensors.csv").string());
  EXPECT_EQ(log.columns, cols);
  ASSERT_EQ(log.rows.size(), in.size());
  for (std::size_t k = 0; k < in.size(); ++k) {
    SensorSample want = in[k];
    want.ir_m[1].reset();
    want.line = k + 2;
    EXPECT_EQ(log.rows[k], want) << "row " << k;
  }
  EXPECT_EQ(cols.names().front(), "t_s");
  EXPECT_EQ(cols.names().back(), "ir_z1_m");
  EXPECT_EQ(ir_column(5), "ir_z2_m");
}

TEST(ReferenceCsv, TruthRowsRoundTripAndTheQuaternionComesFromEulerWhenAbsent) {
  const fs::path d = temp_dir("reference");
  ReferenceRow r;
  r.time_us = 10'000;
  r.position_ned_m = Eigen::Vector3d(1.5, 2.0, -0.3);
  r.velocity_body_m_s = Eigen::Vector3d(0.1, 0.2, 0.3);
  r.euler_rad = Eigen::Vector3d(0.01, -0.02, 0.5);
  r.rate_body_rad_s = Eigen::Vector3d(0.3, 0.2, 0.1);
  r.q_ned_body = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  r.velocity_ned_m_s = Eigen::Vector3d(-1, -2, -3);
  r.gyro_bias_rad_s = Eigen::Vector3d(0.01, 0.02, 0.03);
  r.acc_bias_m_s2 = Eigen::Vector3d(0.1, 0.1, 0.1);
  r.rotor_speed_rad_s = Eigen::Vector4d(300, 301, 302, 303);
  {
    ReferenceCsvWriter w((d / "truth.csv").string());
    w.write(r);
    ReferenceRow only_euler;
    only_euler.time_us = 20'000;
    only_euler.euler_rad = Eigen::Vector3d(0.1, 0.2, 0.3);
    w.write(only_euler);
    w.commit();
  }
  const io::CsvTable t = io::read_csv((d / "truth.csv").string());
  EXPECT_EQ(t.columns, ReferenceColumns{}.names());
  EXPECT_EQ(t.columns.size(), 30u);
  const ReferenceLog log = read_reference_log((d / "truth.csv").string());
  ASSERT_EQ(log.rows.size(), 2u);
  const ReferenceRow& a = log.rows[0];
  EXPECT_EQ(*a.position_ned_m, *r.position_ned_m);
  EXPECT_EQ(*a.velocity_ned_m_s, *r.velocity_ned_m_s);
  EXPECT_EQ(*a.gyro_bias_rad_s, *r.gyro_bias_rad_s);
  EXPECT_EQ(*a.rotor_speed_rad_s, *r.rotor_speed_rad_s);
  EXPECT_LT(a.q_ned_body->angularDistance(*r.q_ned_body), 1e-15);
  const ReferenceRow& b = log.rows[1];
  EXPECT_FALSE(b.position_ned_m);
  ASSERT_TRUE(b.q_ned_body);
  EXPECT_LT(b.q_ned_body->angularDistance(math::quat_from_euler(Eigen::Vector3d(0.1, 0.2, 0.3))), 1e-15);
  EXPECT_EQ(log.at(20'500), &log.rows[1]);
  EXPECT_EQ(log.at(50'000), nullptr);
}

TEST(EstimateCsv, SchemaPlacesEveryGroupAndTheRowFillsIt) {
  EstimateSchema s;
  s.states = {"x_m", "phi_rad"};
  s.kinds = {{"mag", {"x", "y", "z"}}, {"ir_x1", {}}};
  const auto c = s.columns();
  const std::vector<std::string> want = {"t_s",          "x_m",          "phi_rad",      "sigma_x_m",
                                         "sigma_phi_rad", "nis_mag",     "nis_ir_x1",    "innov_mag_x",
                                         "innov_mag_y",  "innov_mag_z",  "innov_ir_x1",  "innov_var_mag_x",
                                         "innov_var_mag_y", "innov_var_mag_z", "innov_var_ir_x1", "status_mag",
                                         "status_ir_x1"};
  EXPECT_EQ(c, want);
  EXPECT_EQ(s.width(), want.size());
  EstimateRow row(s);
  row.start(1'500'000);
  row.set_state(Eigen::Vector2d(1.0, 0.1), Eigen::Vector2d(4.0, 0.01).asDiagonal().toDenseMatrix());
  row.set_measurement(1, 2.5, Eigen::VectorXd::Constant(1, 0.3), Eigen::VectorXd::Constant(1, 0.04));
  EXPECT_EQ(row.cells()[0], 1.5);
  EXPECT_EQ(row.cells()[3], 2.0);  // sigma = sqrt(P_ii)
  EXPECT_EQ(row.cells()[6], 2.5);
  EXPECT_EQ(row.cells()[10], 0.3);
  EXPECT_EQ(row.cells()[14], 0.04);
  EXPECT_TRUE(std::isnan(row.cells()[5]));  // the magnetometer did not update
  row.set_status(1, MeasurementStatus::kRejectedByGate);
  EXPECT_EQ(row.cells()[16], 2.0);          // status_ir_x1: the file's code of a gate rejection
  EXPECT_TRUE(std::isnan(row.cells()[15]));  // status_mag: no sample
  EXPECT_THROW(row.set_measurement(0, 1.0, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)), std::logic_error);
}

LogMetadata full_metadata() {
  LogMetadata m;
  m.source.tool = "quadnav simulate";
  m.source.version = quadnav_version();
  m.source.description = "a \"quoted\" name";
  m.source.inputs = {"configs/scenario.yaml"};
  m.source.seed = 42;
  m.gravity_m_s2 = 9.806;
  m.room = math::Room{6.0, 5.0, 3.1, 0.3};
  MagnetometerMetadata g;
  g.rate_hz = 100.0;
  g.inclination_rad = 1.0471975511965976;
  g.declination_rad = -0.02;
  g.reference_ned = Eigen::Vector3d(0.5, 0.0, 0.8).normalized();
  m.magnetometer = g;
  m.gyro.rate_hz = 100.0;
  m.gyro.full_scale = 8.726646259971647;
  m.accelerometer.rate_hz = 100.0;
  IrSensorMetadata x1;
  x1.offset_body_m = Eigen::Vector3d(0.04, 0.0, 0.0);
  x1.noise_sigma_m = 0.1;
  m.ir[0] = x1;
  IrSensorMetadata z1;
  z1.type = "GP2Y0A700K0F+GP2Y0A02YK";
  z1.min_range_m = 0.2;
  z1.offset_body_m = Eigen::Vector3d(0.0, 0.0, 0.01);
  m.ir[4] = z1;
  return m;
}

TEST(LogMetadata, WritesAndReadsBackExactly) {
  const fs::path d = temp_dir("meta");
  const LogMetadata m = full_metadata();
  write_metadata((d / "meta.yaml").string(), m);
  const LogMetadata r = read_metadata((d / "meta.yaml").string());
  EXPECT_EQ(r.format, kLogFormatVersion);
  EXPECT_EQ(r.source.tool, m.source.tool);
  EXPECT_EQ(r.source.description, m.source.description);
  EXPECT_EQ(r.source.inputs, m.source.inputs);
  EXPECT_EQ(r.source.seed, m.source.seed);
  EXPECT_EQ(r.gravity_m_s2, m.gravity_m_s2);
  ASSERT_TRUE(r.room);
  EXPECT_EQ(r.room->x_room_m, 6.0);
  EXPECT_EQ(r.room->psi_room_rad, 0.3);  // radians are written exactly
  ASSERT_TRUE(r.magnetometer);
  EXPECT_EQ(*r.magnetometer->inclination_rad, *m.magnetometer->inclination_rad);
  EXPECT_EQ(*r.magnetometer->declination_rad, -0.02);
  EXPECT_EQ(*r.magnetometer->reference_ned, *m.magnetometer->reference_ned);
  EXPECT_EQ(r.gyro.full_scale, m.gyro.full_scale);
  EXPECT_FALSE(r.accelerometer.full_scale);
  EXPECT_EQ(r.ir_mask(), 0x11);
  EXPECT_EQ(r.ir[4]->type, "GP2Y0A700K0F+GP2Y0A02YK");
  EXPECT_EQ(r.ir[4]->min_range_m, 0.2);
  EXPECT_EQ(r.ir[0]->offset_body_m, Eigen::Vector3d(0.04, 0.0, 0.0));
  EXPECT_EQ(r.ir[0]->noise_sigma_m, 0.1);
  EXPECT_FALSE(r.ir[4]->noise_sigma_m);
  // Where each key was read, for messages that name both sides of a conflict.
  EXPECT_NE(r.where("room.x_room_m").find("meta.yaml:"), std::string::npos) << r.where("room.x_room_m");
  // A log with no IR sensors writes an empty map that reads back empty.
  LogMetadata none = m;
  none.ir = {};
  write_metadata((d / "none.yaml").string(), none);
  EXPECT_EQ(read_metadata((d / "none.yaml").string()).ir_mask(), 0);
}

TEST(LogMetadata, AcceptsDegreesByHandButNotBothUnits) {
  const std::string base = "quadnav_log_format: 1\nroom: {x_room_m: 4, y_room_m: 4, z_room_m: 3, ";
  const LogMetadata m = parse_metadata(base + "psi_room_deg: 90}\n", "hand.yaml");
  EXPECT_NEAR(m.room->psi_room_rad, 1.5707963267948966, 1e-15);
  try {
    (void)parse_metadata(base + "psi_room_deg: 90, psi_room_rad: 1.5}\n", "both.yaml");
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "both.yaml");
    EXPECT_EQ(e.key(), "room.psi_room_deg");
  }
}

TEST(LogMetadata, BadFilesAreInputErrorsNamingFileKeyAndLine) {
  struct Case {
    std::string yaml, key, fragment;
  };
  const std::vector<Case> cases = {
      {"room: {x_room_m: 4}\n", "quadnav_log_format", "not a quadnav log metadata file"},
      {"quadnav_log_format: 2\n", "quadnav_log_format", "newer"},
      {"quadnav_log_format: 1\nroom: {x_room_m: 4, y_room_m: 4}\n", "room", "z_room_m"},
      {"quadnav_log_format: 1\nroom: {x_room_m: -4, y_room_m: 4, z_room_m: 4}\n", "room.x_room_m", "outside"},
      {"quadnav_log_format: 1\ngravity_m_s2: 9.8\nroom_size: 4\n", "room_size", "unknown key"},
      {"quadnav_log_format: 1\nir:\n  X1: {min_range_m: 2, max_range_m: 1, rate_hz: 70}\n", "ir.X1.max_range_m",
       "greater than"},
      {"quadnav_log_format: 1\nir:\n  X7: {min_range_m: 1, max_range_m: 2, rate_hz: 70}\n", "ir.X7", "unknown key"},
      {"quadnav_log_format: 1\nmagnetometer: {unit: uT, inclination_deg: 60}\n", "magnetometer.declination_rad",
       "together"},
      {"quadnav_log_format: 1\nmagnetometer: {unit: uT, reference_ned: [0, 0, 0]}\n", "magnetometer.reference_ned",
       "zero"},
  };
  for (const Case& c : cases) {
    try {
      (void)parse_metadata(c.yaml, "bad.meta.yaml");
      ADD_FAILURE() << "no error for:\n" << c.yaml;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.file(), "bad.meta.yaml");
      EXPECT_EQ(e.key(), c.key) << c.yaml << e.what();
      EXPECT_GT(e.line(), 0u) << c.yaml;
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos) << e.what();
    }
  }
}

TEST(LogMetadata, LivesBesideTheLogNamedAfterIt) {
  EXPECT_EQ(metadata_path_for("out/sensors.csv"), "out/meta.yaml");
  EXPECT_EQ(metadata_path_for("out/truth.csv"), "out/meta.yaml");
  EXPECT_EQ(metadata_path_for("d/10_trial_A.sensors.csv"), "d/10_trial_A.meta.yaml");
  EXPECT_EQ(metadata_path_for("d/10_trial_A.reference.csv"), "d/10_trial_A.meta.yaml");
  EXPECT_EQ(metadata_path_for("d/run_sensors.csv"), "d/run_meta.yaml");
  EXPECT_EQ(metadata_path_for("d/mysensors.csv"), "d/mysensors.meta.yaml");
  EXPECT_EQ(metadata_path_for("flight.csv"), "flight.meta.yaml");
  const fs::path d = temp_dir("find");
  EXPECT_FALSE(find_metadata((d / "sensors.csv").string()));
  write_metadata((d / "meta.yaml").string(), full_metadata());
  const auto m = find_metadata((d / "sensors.csv").string());
  ASSERT_TRUE(m);
  EXPECT_EQ(m->room->y_room_m, 5.0);
}

}  // namespace
}  // namespace quadnav::records
