// `quadnav export DIR --tum` from the outside (issue 6, item 4): the TUM files read back to the
// positions and attitudes of estimate.csv and truth.csv; bad input is exit code 2. `--tum --enu`
// against `--tum` by the rotation it states, and `--ulog` (issue 17, item 2) read back with our
// ULog reader topic by topic and imported back with `quadnav import ulog`.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/ulog/reader.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

struct TumPose {
  double t, x, y, z, qx, qy, qz, qw;
};

struct TumFile {
  std::vector<std::string> comments;
  std::vector<TumPose> poses;
  bool well_formed{true};
};

TumFile read_tum(const fs::path& p) {
  TumFile f;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      f.comments.push_back(line);
      continue;
    }
    std::istringstream ss(line);
    TumPose q{};
    std::string extra;
    if (!(ss >> q.t >> q.x >> q.y >> q.z >> q.qx >> q.qy >> q.qz >> q.qw) || (ss >> extra)) f.well_formed = false;
    f.poses.push_back(q);
  }
  return f;
}

void expect_rel(double got, double want, const char* what, std::size_t row) {
  EXPECT_LE(std::abs(got - want), 1e-9 * std::max(1.0, std::abs(want))) << what << " row " << row;
}

class ExportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fresh_dir("export");
    write_file(root_ / "s.yaml", kTwoSecondFlight);
    const std::string sim = (root_ / "sim").string();
    CliResult r = run_quadnav("-q simulate " + (root_ / "s.yaml").string() + " --out " + sim);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    for (const char* filter : {"full", "ahrs"}) {
      r = run_quadnav("-q estimate " + sim + "/sensors.csv --reference " + sim + "/truth.csv --filter " + filter +
                      " --out " + sim + "/" + filter);
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
  }
  static fs::path root_;
};
fs::path ExportCli::root_;

// Poses of a TUM file against the CSV it came from: time and position exactly (to 1e-9
// relative), the quaternion unit and, turned back into Euler angles, equal to the CSV's.
void expect_round_trip(const TumFile& tum, const io::CsvTable& csv, bool has_position) {
  ASSERT_TRUE(tum.well_formed);
  ASSERT_EQ(tum.poses.size(), csv.rows.size());
  const auto c = [&](const char* name) { return *csv.column(name); };
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const auto& row = csv.rows[k];
    const TumPose& p = tum.poses[k];
    expect_rel(p.t, row[c("t_s")], "t", k);
    if (has_position) {
      expect_rel(p.x, row[c("x_m")], "x", k);
      expect_rel(p.y, row[c("y_m")], "y", k);
      expect_rel(p.z, row[c("z_m")], "z", k);
    } else {
      EXPECT_EQ(p.x, 0.0);
      EXPECT_EQ(p.y, 0.0);
      EXPECT_EQ(p.z, 0.0);
    }
    const Eigen::Quaterniond q(p.qw, p.qx, p.qy, p.qz);  // TUM: scalar last
    EXPECT_NEAR(q.norm(), 1.0, 1e-12) << "row " << k;
    const Eigen::Vector3d euler = math::euler_from_quat(q);
    EXPECT_NEAR(math::wrap_pi(euler(0) - row[c("phi_rad")]), 0.0, 1e-9) << "phi row " << k;
    EXPECT_NEAR(math::wrap_pi(euler(1) - row[c("theta_rad")]), 0.0, 1e-9) << "theta row " << k;
    EXPECT_NEAR(math::wrap_pi(euler(2) - row[c("psi_rad")]), 0.0, 1e-9) << "psi row " << k;
    // And the rotation is R_ned_body (3-5) itself, not its transpose.
    const Eigen::Matrix3d R = math::dcm_from_euler(row[c("phi_rad")], row[c("theta_rad")], row[c("psi_rad")]);
    EXPECT_LT((q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-9) << "row " << k;
  }
}

TEST_F(ExportCli, FullEstimateAndTruthRoundTrip) {
  const fs::path sim = root_ / "sim";
  const fs::path out = root_ / "tum_full";
  const CliResult r = run_quadnav("export " + (sim / "full").string() + " --tum --reference " +
                                  (sim / "truth.csv").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TumFile est = read_tum(out / "estimate.tum");
  ASSERT_FALSE(est.comments.empty());
  EXPECT_NE(est.comments[0].find("estimate"), std::string::npos);
  expect_round_trip(est, io::read_csv((sim / "full" / "estimate.csv").string()), true);
  const TumFile truth = read_tum(out / "truth.tum");
  const io::CsvTable truth_csv = io::read_csv((sim / "truth.csv").string());
  expect_round_trip(truth, truth_csv, true);
  // truth.csv's own quaternion (qw, qx, qy, qz) is written, the same up to sign.
  for (std::size_t k = 0; k < truth_csv.rows.size(); k += 17) {
    const auto& row = truth_csv.rows[k];
    const TumPose& p = truth.poses[k];
    const double dot = p.qw * row[*truth_csv.column("qw")] + p.qx * row[*truth_csv.column("qx")] +
                       p.qy * row[*truth_csv.column("qy")] + p.qz * row[*truth_csv.column("qz")];
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-12) << "row " << k;
  }
}

TEST_F(ExportCli, AhrsEstimateHasZeroPositionAndSaysSo) {
  const fs::path sim = root_ / "sim";
  const fs::path out = root_ / "tum_ahrs";
  const CliResult r = run_quadnav("export " + (sim / "ahrs").string() + " --tum --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TumFile est = read_tum(out / "estimate.tum");
  expect_round_trip(est, io::read_csv((sim / "ahrs" / "estimate.csv").string()), false);
  bool said = false;
  for (const auto& c : est.comments) said = said || c.find("written as 0") != std::string::npos;
  EXPECT_TRUE(said);
  // The estimate was run with --reference: summary.json names it, so truth.tum is written.
  EXPECT_TRUE(fs::exists(out / "truth.tum")) << "the reference summary.json names was not used";
  // Without a reference there is none to find.
  const fs::path bare = root_ / "ahrs_no_ref";
  CliResult e = run_quadnav("-q estimate " + (sim / "sensors.csv").string() + " --filter ahrs --out " + bare.string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_EQ(read_file(bare / "summary.json").find("\"reference\""), std::string::npos);
  const fs::path out2 = root_ / "tum_ahrs_no_ref";
  e = run_quadnav("export " + bare.string() + " --tum --out " + out2.string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_TRUE(fs::exists(out2 / "estimate.tum"));
  EXPECT_FALSE(fs::exists(out2 / "truth.tum")) << "no reference given or found";
}

TEST_F(ExportCli, TruthInTheDirectoryIsFoundAndOutDefaultsToTheDirectory) {
  const fs::path d = root_ / "copy";
  fs::create_directories(d);
  fs::copy_file(root_ / "sim" / "truth.csv", d / "truth.csv", fs::copy_options::overwrite_existing);
  const CliResult r = run_quadnav("export " + d.string() + " --tum");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "truth.tum"));
  EXPECT_FALSE(fs::exists(d / "estimate.tum"));
  for (const auto& e : fs::directory_iterator(d)) {
    EXPECT_EQ(e.path().string().find(".part-"), std::string::npos) << e.path();
  }
}

TEST_F(ExportCli, BadInputIsExitCode2) {
  const fs::path d = fresh_dir("export_bad");
  CliResult r = run_quadnav("export " + (d / "nope").string() + " --tum");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_quadnav("export " + d.string() + " --tum");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nothing to export"), std::string::npos) << r.output;
  r = run_quadnav("export " + (root_ / "sim" / "full").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--tum"), std::string::npos) << r.output;
  r = run_quadnav("export " + (root_ / "sim" / "full").string() + " --tum --reference " + (d / "no.csv").string() +
                  " --out " + (d / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  write_file(d / "estimate.csv", "t_s,x_m\n0,1\n");
  r = run_quadnav("export " + d.string() + " --tum");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("attitude"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "estimate.tum"));
}

// --- --tum --enu -------------------------------------------------------------------------------

// The text of a TUM file's first column, row by row (the times exactly as printed).
std::vector<std::string> tum_times(const fs::path& p) {
  std::vector<std::string> t;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') t.push_back(line.substr(0, line.find(' ')));
  }
  return t;
}

TEST_F(ExportCli, TumEnuIsTheTumRotatedAsStated) {
  const fs::path sim = root_ / "sim";
  const fs::path out = root_ / "tum_enu";
  CliResult r = run_quadnav("-q export " + (sim / "full").string() + " --tum --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("export " + (sim / "full").string() + " --tum --enu --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("estimate_enu.tum"), std::string::npos) << r.output;
  for (const char* name : {"estimate", "truth"}) {
    const TumFile ned = read_tum(out / (std::string(name) + ".tum"));
    const TumFile enu = read_tum(out / (std::string(name) + "_enu.tum"));
    ASSERT_TRUE(enu.well_formed);
    ASSERT_EQ(enu.poses.size(), ned.poses.size());
    ASSERT_GT(enu.poses.size(), 100u);
    // The times are the same text: printed exactly, from the same integer microseconds.
    EXPECT_EQ(tum_times(out / (std::string(name) + "_enu.tum")), tum_times(out / (std::string(name) + ".tum")));
    // docs/log-format.md: p_enu = (p_e, p_n, -p_d); R_enu_flu = R_enu_ned R_ned_frd R_frd_flu.
    Eigen::Matrix3d R_enu_ned;
    R_enu_ned << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    const Eigen::Matrix3d R_frd_flu = Eigen::Vector3d(1, -1, -1).asDiagonal();
    for (std::size_t k = 0; k < ned.poses.size(); ++k) {
      const TumPose& a = ned.poses[k];
      const TumPose& b = enu.poses[k];
      EXPECT_EQ(b.x, a.y) << k;
      EXPECT_EQ(b.y, a.x) << k;
      EXPECT_EQ(b.z, -a.z) << k;
      const Eigen::Matrix3d R_ned = Eigen::Quaterniond(a.qw, a.qx, a.qy, a.qz).toRotationMatrix();
      const Eigen::Quaterniond q_enu(b.qw, b.qx, b.qy, b.qz);
      EXPECT_NEAR(q_enu.norm(), 1.0, 1e-12) << k;
      EXPECT_LT((q_enu.toRotationMatrix() - R_enu_ned * R_ned * R_frd_flu).cwiseAbs().maxCoeff(), 1e-12) << k;
      // The body's up axis is ENU's up when the vehicle is level: z_flu = -z_frd.
    }
    bool said = false;
    for (const auto& c : enu.comments) said = said || c.find("R_enu_flu") != std::string::npos;
    EXPECT_TRUE(said) << "the header states the rotation";
  }
  r = run_quadnav("export " + (sim / "full").string() + " --enu --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--enu"), std::string::npos) << r.output;
}

// --- --ulog ------------------------------------------------------------------------------------

// A ULog field's value (element k) of data message i.
double value(const ulog::Log& log, const ulog::Subscription& s, std::size_t i, const char* field, std::uint32_t k = 0) {
  const ulog::Field* f = s.layout.find(field);
  EXPECT_NE(f, nullptr) << s.name << "." << field;
  return f == nullptr ? std::nan("") : ulog::read_number(log.data(s, i), *f, k);
}

// Equal to a value written as float32: the float the double rounds to, or both NaN (an empty cell).
bool same_float(double got, double want) {
  return std::isnan(want) ? std::isnan(got) : got == static_cast<double>(static_cast<float>(want));
}

// A CSV table's rows against a quadnav_* topic: a field per column but t_s, a message per row at
// PX4 time t_us + origin, every cell as float32.
void expect_table_topic(const ulog::Log& log, const char* topic, const io::CsvTable& csv, std::uint64_t origin) {
  const ulog::Subscription* s = log.find(topic);
  ASSERT_NE(s, nullptr) << topic;
  ASSERT_EQ(s->size(), csv.rows.size()) << topic;
  ASSERT_EQ(s->layout.fields.size(), csv.columns.size()) << topic << ": timestamp + every column but t_s";
  const std::size_t tc = *csv.column("t_s");
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    EXPECT_EQ(s->time_us[i], math::to_microseconds(csv.rows[i][tc]) + origin) << topic << " row " << i;
    for (std::size_t c = 0; c < csv.columns.size(); ++c) {
      if (c == tc) continue;
      const double got = value(log, *s, i, csv.columns[c].c_str());
      if (!same_float(got, csv.rows[i][c]) && mismatches++ < 5) {
        ADD_FAILURE() << topic << "." << csv.columns[c] << " row " << i << ": " << got << " for " << csv.rows[i][c];
      }
    }
  }
  EXPECT_EQ(mismatches, 0u) << topic;
}

class ExportUlog : public ExportCli {
 protected:
  static void SetUpTestSuite() {
    if (root_.empty() || !fs::exists(root_ / "sim" / "full" / "estimate.csv")) ExportCli::SetUpTestSuite();
    const CliResult r = run_quadnav("export " + (root_ / "sim" / "full").string() + " --ulog --out " + (root_ / "ulog").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    output_ = r.output;
  }
  static std::string output_;
};
std::string ExportUlog::output_;

TEST_F(ExportUlog, EveryTopicAndFieldReadsBackWithOurReader) {
  const fs::path sim = root_ / "sim";
  EXPECT_NE(output_.find("wrote " + (root_ / "ulog").string() + "/run.ulg"), std::string::npos) << output_;
  const ulog::Log log = ulog::read_file((root_ / "ulog" / "run.ulg").string());
  EXPECT_TRUE(log.truncations.empty());
  EXPECT_TRUE(log.unknown_messages.empty());
  constexpr std::uint64_t kOrigin = 1'000'000;  // ulog::kDefaultTimeOrigin_us: a simulated run has no PX4 time
  EXPECT_EQ(log.start_time_us, kOrigin);
  // What Flight Review reads for its header, and the vehicle type.
  EXPECT_EQ(log.info.at("sys_name").text(), "quadnav");
  EXPECT_EQ(log.info.at("ver_hw").text(), "quadnav simulate");
  EXPECT_TRUE(log.info.at("ver_sw").text().value_or("").starts_with("0."));
  EXPECT_EQ(log.info.at("quadnav_mag_unit").text(), "norm");
  EXPECT_TRUE(log.info.contains("quadnav_verdict"));
  EXPECT_EQ(log.parameters.at("MAV_TYPE").value, 2.0);

  // Every column of the run's three CSV files, in quadnav's own topics.
  const io::CsvTable estimate = io::read_csv((sim / "full" / "estimate.csv").string());
  const io::CsvTable truth = io::read_csv((sim / "truth.csv").string());
  const io::CsvTable commands = io::read_csv((sim / "commands.csv").string());
  expect_table_topic(log, "quadnav_estimate", estimate, kOrigin);
  expect_table_topic(log, "quadnav_truth", truth, kOrigin);
  expect_table_topic(log, "quadnav_commands", commands, kOrigin);

  // The sensors under PX4's names: sensor_combined (gyro and accelerometer of one time: relative 0).
  const io::CsvTable sensors = io::read_csv((sim / "sensors.csv").string());
  const auto col = [](const io::CsvTable& t, const char* n) { return *t.column(n); };
  const ulog::Subscription* sc = log.find("sensor_combined");
  ASSERT_NE(sc, nullptr);
  std::size_t i = 0;
  for (const auto& row : sensors.rows) {
    if (std::isnan(row[col(sensors, "gyro_x_rad_s")])) continue;
    ASSERT_LT(i, sc->size());
    EXPECT_EQ(sc->time_us[i], math::to_microseconds(row[0]) + kOrigin);
    for (std::uint32_t k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_float(value(log, *sc, i, "gyro_rad", k), row[col(sensors, "gyro_x_rad_s") + k])) << i;
      EXPECT_TRUE(same_float(value(log, *sc, i, "accelerometer_m_s2", k), row[col(sensors, "acc_x_m_s2") + k])) << i;
    }
    EXPECT_EQ(value(log, *sc, i, "accelerometer_timestamp_relative"), 0.0);
    ++i;
  }
  EXPECT_EQ(i, sc->size());
  // The normalised magnetometer as it is (quadnav_mag_unit says so).
  const ulog::Subscription* mag = log.find("vehicle_magnetometer");
  ASSERT_NE(mag, nullptr);
  EXPECT_TRUE(same_float(value(log, *mag, 0, "magnetometer_ga", 1), sensors.rows[0][col(sensors, "mag_y_norm")]));
  // One distance_sensor instance per IR ranger, facing where the ranger looks (math::ir_axis_body).
  const std::vector<const ulog::Subscription*> ds = log.instances("distance_sensor");
  ASSERT_EQ(ds.size(), 6u);
  const char* ir[] = {"ir_x1_m", "ir_x2_m", "ir_y1_m", "ir_y2_m", "ir_z1_m", "ir_z2_m"};
  const double orientation[] = {0, 4, 2, 6, 25, 24};  // forward, backward, right, left, down, up
  for (std::size_t k = 0; k < 6; ++k) {
    const ulog::Subscription* d = log.find("distance_sensor", static_cast<std::uint8_t>(k));
    ASSERT_NE(d, nullptr) << k;
    std::size_t j = 0;
    for (const auto& row : sensors.rows) {
      const double range = row[col(sensors, ir[k])];
      if (std::isnan(range)) continue;
      ASSERT_LT(j, d->size());
      EXPECT_TRUE(same_float(value(log, *d, j, "current_distance"), range)) << ir[k] << " " << j;
      EXPECT_EQ(value(log, *d, j, "orientation"), orientation[k]);
      EXPECT_EQ(value(log, *d, j, "type"), 2.0);  // infrared
      ++j;
    }
    EXPECT_EQ(j, d->size()) << ir[k];
  }

  // The estimate's pose: vehicle_attitude.q = q_ned_body (w, x, y, z), vehicle_local_position NED.
  const ulog::Subscription* att = log.find("vehicle_attitude");
  const ulog::Subscription* pos = log.find("vehicle_local_position");
  ASSERT_NE(att, nullptr);
  ASSERT_NE(pos, nullptr);
  ASSERT_EQ(att->size(), estimate.rows.size());
  ASSERT_EQ(pos->size(), estimate.rows.size());
  for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
    const auto& row = estimate.rows[k];
    const Eigen::Quaterniond q = math::quat_from_euler(row[col(estimate, "phi_rad")], row[col(estimate, "theta_rad")],
                                                       row[col(estimate, "psi_rad")]);
    const double want[] = {q.w(), q.x(), q.y(), q.z()};
    for (std::uint32_t c = 0; c < 4; ++c) EXPECT_NEAR(value(log, *att, k, "q", c), want[c], 1e-7) << k;
    EXPECT_EQ(value(log, *att, k, "timestamp_sample"), static_cast<double>(att->time_us[k]));
    EXPECT_TRUE(same_float(value(log, *pos, k, "x"), row[col(estimate, "x_m")])) << k;
    EXPECT_TRUE(same_float(value(log, *pos, k, "y"), row[col(estimate, "y_m")])) << k;
    EXPECT_TRUE(same_float(value(log, *pos, k, "z"), row[col(estimate, "z_m")])) << k;
    EXPECT_EQ(value(log, *pos, k, "xy_valid"), row[col(estimate, "position_valid")]) << k;
    EXPECT_EQ(value(log, *pos, k, "v_z_valid"), row[col(estimate, "velocity_valid")]) << k;
    // NED velocity = R_ned_body (u, v, w).
    const Eigen::Vector3d v = q * Eigen::Vector3d(row[col(estimate, "u_m_s")], row[col(estimate, "v_m_s")], row[col(estimate, "w_m_s")]);
    EXPECT_NEAR(value(log, *pos, k, "vx"), v.x(), 1e-6) << k;
    EXPECT_NEAR(value(log, *pos, k, "vz"), v.z(), 1e-6) << k;
    EXPECT_NEAR(value(log, *pos, k, "eph"), std::hypot(row[col(estimate, "sigma_x_m")], row[col(estimate, "sigma_y_m")]), 1e-6);
    EXPECT_TRUE(same_float(value(log, *pos, k, "epv"), row[col(estimate, "sigma_z_m")])) << k;
  }
  // The truth's: the _groundtruth twins, with truth.csv's NED velocity.
  const ulog::Subscription* gt = log.find("vehicle_local_position_groundtruth");
  ASSERT_NE(gt, nullptr);
  ASSERT_NE(log.find("vehicle_attitude_groundtruth"), nullptr);
  ASSERT_EQ(gt->size(), truth.rows.size());
  for (std::size_t k = 0; k < truth.rows.size(); k += 7) {
    EXPECT_TRUE(same_float(value(log, *gt, k, "x"), truth.rows[k][col(truth, "x_m")])) << k;
    EXPECT_TRUE(same_float(value(log, *gt, k, "vy"), truth.rows[k][col(truth, "ve_m_s")])) << k;
    EXPECT_EQ(value(log, *gt, k, "xy_valid"), 1.0);
  }
  // The commands: actuator_outputs carries the commanded rotor speeds (sim's commands.csv names).
  const ulog::Subscription* act = log.find("actuator_outputs");
  ASSERT_NE(act, nullptr) << "commands.csv's omega_cmd_* columns were not found";
  ASSERT_EQ(act->size(), commands.rows.size());
  EXPECT_EQ(value(log, *act, 0, "noutputs"), 4.0);
  for (std::uint32_t m = 0; m < 4; ++m) {
    EXPECT_TRUE(same_float(value(log, *act, 3, "output", m), commands.rows[3][col(commands, "omega_cmd_1_rad_s") + m]));
  }
  const ulog::Subscription* sp = log.find("vehicle_local_position_setpoint");
  ASSERT_NE(sp, nullptr);
  EXPECT_TRUE(same_float(value(log, *sp, 5, "z"), commands.rows[5][col(commands, "z_d_m")]));
  const ulog::Subscription* asp = log.find("vehicle_attitude_setpoint");
  ASSERT_NE(asp, nullptr);
  ASSERT_EQ(asp->size(), commands.rows.size());
  for (std::size_t k = 0; k < commands.rows.size(); k += 11) {
    const auto& row = commands.rows[k];
    EXPECT_TRUE(same_float(value(log, *asp, k, "roll_body"), row[col(commands, "phi_d_rad")])) << k;
    const Eigen::Quaterniond q =
        math::quat_from_euler(row[col(commands, "phi_d_rad")], row[col(commands, "theta_d_rad")], row[col(commands, "psi_d_rad")]);
    EXPECT_NEAR(value(log, *asp, k, "q_d", 0), q.w(), 1e-7) << k;
    EXPECT_NEAR(value(log, *asp, k, "q_d", 1), q.x(), 1e-7) << k;
  }
  // Data in time order across the topics, as PX4's logger writes them.
  std::uint64_t last = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> at;  // (file offset, time)
  for (const ulog::Subscription& s : log.subscriptions) {
    for (std::size_t m = 0; m < s.size(); ++m) at.emplace_back(s.data_offset[m], s.time_us[m]);
  }
  std::sort(at.begin(), at.end());
  for (const auto& [offset, t] : at) {
    EXPECT_GE(t, last) << "byte " << offset;
    last = t;
  }
}

TEST_F(ExportUlog, ImportedBackGivesTheSensorsAndTheEstimate) {
  const fs::path sim = root_ / "sim";
  const fs::path imp = root_ / "ulog_import";
  const CliResult r = run_quadnav("-q import ulog " + (root_ / "ulog" / "run.ulg").string() + " --out " + imp.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::CsvTable a = io::read_csv((sim / "sensors.csv").string());
  const io::CsvTable b = io::read_csv((imp / "sensors.csv").string());
  // float32 in the ULog: a relative 2^-24 (6e-8) of the value; 1e-7 with the text's rounding.
  const auto near = [](double got, double want) { return std::abs(got - want) <= 1e-7 * std::max(1.0, std::abs(want)); };
  // The times exactly: PX4 time t_us + 1 s back to t_s (source.time_origin_us).
  EXPECT_NE(read_file(imp / "meta.yaml").find("time_origin_us: 1000000"), std::string::npos);
  EXPECT_NE(read_file(imp / "meta.yaml").find("unit: \"norm\""), std::string::npos) << "the magnetometer's own unit";
  std::size_t j = 0, z1 = 0;
  for (const auto& row : a.rows) {
    // A row of the other rangers alone has no counterpart: the import takes the downward one only.
    const double z = row[*a.column("ir_z1_m")];
    const bool z_in_range = !std::isnan(z) && z >= 0.2 && z <= 5.5;  // meta.yaml's Z1 range
    if (std::isnan(row[*a.column("gyro_x_rad_s")]) && std::isnan(row[*a.column("mag_x_norm")]) && !z_in_range) continue;
    ASSERT_LT(j, b.rows.size());
    ASSERT_EQ(math::to_microseconds(b.rows[j][0]), math::to_microseconds(row[0]));
    for (const char* c : {"gyro_x_rad_s", "gyro_z_rad_s", "acc_y_m_s2", "acc_z_m_s2", "mag_x_norm", "mag_z_norm"}) {
      const double want = row[*a.column(c)], got = b.rows[j][*b.column(c)];
      EXPECT_TRUE(std::isnan(want) ? std::isnan(got) : near(got, want)) << c << " row " << j << ": " << got << " for " << want;
    }
    // The downward ranger is Z1 again; a reading outside the metadata's range is dropped, as
    // the import drops PX4's (the simulated one reports below its 0.2 m now and then).
    const double zb = b.rows[j][*b.column("ir_z1_m")];
    if (z_in_range) {
      EXPECT_TRUE(near(zb, z)) << j;
      ++z1;
    } else {
      EXPECT_TRUE(std::isnan(zb)) << j;
    }
    ++j;
  }
  EXPECT_EQ(j, b.rows.size());
  EXPECT_GT(z1, 30u);
  // The estimate comes back as the import's reference (PX4's own estimate).
  const io::CsvTable est = io::read_csv((sim / "full" / "estimate.csv").string());
  const io::CsvTable ref = io::read_csv((imp / "reference.csv").string());
  std::size_t k = 0;
  for (const auto& row : est.rows) {
    if (row[*est.column("position_valid")] == 0.0) continue;  // xy_valid false: the import leaves it out
    ASSERT_LT(k, ref.rows.size());
    EXPECT_EQ(math::to_microseconds(ref.rows[k][0]), math::to_microseconds(row[0]));
    for (const char* c : {"x_m", "y_m", "z_m"}) EXPECT_TRUE(near(ref.rows[k][*ref.column(c)], row[*est.column(c)])) << c << k;
    for (const char* c : {"phi_rad", "theta_rad", "psi_rad"}) {
      EXPECT_NEAR(math::wrap_pi(ref.rows[k][*ref.column(c)] - row[*est.column(c)]), 0.0, 1e-6) << c << k;
    }
    ++k;
  }
  EXPECT_GT(k, 100u);
}

TEST_F(ExportUlog, BadInputIsExitCode2AndWritesNothing) {
  const fs::path d = fresh_dir("export_ulog_bad");
  std::string est = read_file(root_ / "sim" / "full" / "estimate.csv");
  est.replace(est.find("sigma_x_m"), 9, "sigma-x_m");
  write_file(d / "estimate.csv", est);
  const CliResult r = run_quadnav("export " + d.string() + " --ulog");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("estimate.csv:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sigma-x_m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "run.ulg"));
}

}  // namespace
}  // namespace quadnav::testing
