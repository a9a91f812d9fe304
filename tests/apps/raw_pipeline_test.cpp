// The real-log path from the outside (issue 5, items 2, 4, 5): `quadnav simulate` writes the
// downlink bytes, `quadnav decode` turns them into counts, `quadnav calibrate` into SI sensors,
// `quadnav estimate` into a trajectory; `quadnav fit` recovers calibration constants.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// App. C factors (docs/calibration.md): the model the simulator encodes with.
constexpr double kPi = std::numbers::pi;
const double kGyroScale[3] = {720.0 * kPi / (457.0 * 180.0), 720.0 * kPi / (437.0 * 180.0),
                              720.0 * kPi / (696.0 * 180.0)};
constexpr double kAccScale = 9.8065 / 100.0;
constexpr double kZero = 512.0;
constexpr double kDownlinkHz = 100.8065;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// configs/scenario.yaml (the default flight) with some top-level or telemetry keys replaced.
std::string default_flight_yaml(std::uint64_t seed, double byte_error_rate, double duration_s = 60.0,
                                const std::string& downlink_check = "none") {
  std::istringstream in(slurp(fs::path(QUADNAV_SOURCE_DIR) / "configs" / "scenario.yaml"));
  std::string out, line;
  int replaced = 0;
  while (std::getline(in, line)) {
    if (line.rfind("duration_s:", 0) == 0) {
      line = "duration_s: " + std::to_string(duration_s), ++replaced;
    } else if (line.rfind("seed:", 0) == 0) {
      line = "seed: " + std::to_string(seed), ++replaced;
    } else if (line.rfind("  raw_bin:", 0) == 0) {
      line = "  raw_bin: true", ++replaced;
    } else if (line.rfind("  byte_error_rate:", 0) == 0) {
      line = "  byte_error_rate: " + std::to_string(byte_error_rate), ++replaced;
    } else if (line.rfind("  downlink_check:", 0) == 0) {
      line = "  downlink_check: " + downlink_check, ++replaced;
    }
    out += line + "\n";
  }
  EXPECT_EQ(replaced, 5) << "configs/scenario.yaml lost one of the keys this test sets";
  return out;
}

/// Flies the default flight with raw.bin into dir/sim.
void simulate(const fs::path& dir, std::uint64_t seed, double byte_error_rate, double duration_s = 60.0,
              const std::string& downlink_check = "none") {
  write_file(dir / "scenario.yaml", default_flight_yaml(seed, byte_error_rate, duration_s, downlink_check));
  const CliResult r = run_quadnav("-q simulate " + (dir / "scenario.yaml").string() + " --out " + (dir / "sim").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir / "sim" / "raw.bin"));
}

/// The calibration of the simulated vehicle: the simulated room (4 x 4 x 4 m, psi_room 0), every IR
/// sensor a GP2Y0A700K0F, Z2 looking up (downward_pair false), no static segment (the simulated
/// flight starts hovering: the zeros are the simulator's 512), no lever arm (the estimator models
/// the mounting points).
std::string sim_calibration_yaml(double ir_bias_correction_m) {
  return "static_segment:\n  mode: none\n"
         "ir:\n"
         "  gp2y0a700k0f:\n    bias_correction_m: " +
         std::to_string(ir_bias_correction_m) +
         "\n"
         "  types: {x1: gp2y0a700k0f, x2: gp2y0a700k0f, y1: gp2y0a700k0f, y2: gp2y0a700k0f, z1: gp2y0a700k0f, "
         "z2: gp2y0a700k0f}\n"
         "  downward_pair: false\n"
         "  lever_arm_correction: false\n"
         "room: {x_room_m: 4.0, y_room_m: 4.0, z_room_m: 4.0, psi_room_deg: 0.0}\n";
}

const io::CsvTable& require_columns(const io::CsvTable& t, const std::vector<std::string>& cols) {
  for (const auto& c : cols) EXPECT_TRUE(t.column(c).has_value()) << t.file << " lacks " << c;
  return t;
}

double cell(const io::CsvTable& t, std::size_t row, const std::string& col) { return t.rows[row][*t.column(col)]; }

/// Index of the last row with t_s <= t whose `col` is not empty (rows sorted by t_s), or -1.
long latest(const io::CsvTable& t, double t_s, const std::string& col, std::size_t& cursor, long& last) {
  const std::size_t ti = *t.column("t_s"), ci = *t.column(col);
  while (cursor < t.rows.size() && t.rows[cursor][ti] <= t_s + 1e-9) {
    if (!std::isnan(t.rows[cursor][ci])) last = static_cast<long>(cursor);
    ++cursor;
  }
  return last;
}

// ---------------------------------------------------------------------------------------------

TEST(RawPipelineCli, EverySubcommandHasHelp) {
  for (const char* sub : {"decode", "calibrate", "fit", "fit ir", "fit mag-throttle", "fit inclination", "fit room"}) {
    const CliResult r = run_quadnav(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub << "\n" << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
  const CliResult r = run_quadnav("fit");
  EXPECT_EQ(r.exit_code, 2) << r.output;  // a fit needs its kind
  EXPECT_EQ(run_quadnav("fit magnet x.csv").exit_code, 2);
}

TEST(RawPipelineCli, DecodeGivesTheCountsTheSimulatorEncoded) {
  const fs::path dir = fresh_dir("raw_roundtrip");
  simulate(dir, 1, 0.0, 20.0);
  const CliResult r = run_quadnav("decode " + (dir / "sim" / "raw.bin").string() + " --out " + (dir / "dec").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node sim = YAML::LoadFile((dir / "sim" / "summary.json").string());
  const YAML::Node err = YAML::LoadFile((dir / "dec" / "errors.json").string());
  const auto packs = sim["telemetry"]["packs"].as<std::uint64_t>();
  EXPECT_EQ(packs, static_cast<std::uint64_t>(std::floor(20.0 * kDownlinkHz)) + 1);
  EXPECT_EQ(err["bytes"].as<std::uint64_t>(), 60 * packs);
  EXPECT_EQ(err["frames_ok"].as<std::uint64_t>(), 20 * packs);
  EXPECT_EQ(err["packs"]["complete"].as<std::uint64_t>(), packs);
  EXPECT_EQ(err["packs"]["lost"].as<std::uint64_t>(), 0u);

  // Rebuild the IMU and throttle counts from the SI files the same flight wrote: each pack
  // carries the latest sample at or before its time (8-1), through the App. C factors.
  const io::CsvTable raw = io::read_csv((dir / "dec" / "raw.csv").string());
  const io::CsvTable sensors = io::read_csv((dir / "sim" / "sensors.csv").string());
  const io::CsvTable commands = io::read_csv((dir / "sim" / "commands.csv").string());
  ASSERT_EQ(raw.rows.size(), packs);
  require_columns(raw, {"t_s", "acc_x", "mag_z", "ir_z2", "gyro_z", "battery", "rc_throttle", "rc_yaw"});
  std::size_t cur_s = 0, cur_c = 0;
  long last_s = -1, last_c = -1;
  std::size_t compared = 0;
  for (std::size_t k = 0; k < raw.rows.size(); ++k) {
    const double t = cell(raw, k, "t_s");
    EXPECT_NEAR(t, static_cast<double>(k) / kDownlinkHz, 1e-6);
    const long s = latest(sensors, t, "gyro_x_rad_s", cur_s, last_s);
    const long c = latest(commands, t, "u_motor_1_V", cur_c, last_c);
    ASSERT_GE(s, 0);
    ASSERT_GE(c, 0);
    const auto si = static_cast<std::size_t>(s), ci = static_cast<std::size_t>(c);
    const char* gyro[3] = {"gyro_x", "gyro_y", "gyro_z"};
    const char* gyro_si[3] = {"gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"};
    const char* acc[3] = {"acc_x", "acc_y", "acc_z"};
    const char* acc_si[3] = {"acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2"};
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(cell(raw, k, gyro[i]), std::nearbyint(kZero + cell(sensors, si, gyro_si[i]) / kGyroScale[i])) << k;
      EXPECT_EQ(cell(raw, k, acc[i]), std::nearbyint(kZero + cell(sensors, si, acc_si[i]) / kAccScale)) << k;
    }
    double v = 0.0;
    for (const char* m : {"u_motor_1_V", "u_motor_2_V", "u_motor_3_V", "u_motor_4_V"}) v += cell(commands, ci, m);
    const double u = std::clamp(v / 4.0 / 12.0, 0.0, 1.0);  // mean voltage / u_max (A-1: 12 V)
    EXPECT_EQ(cell(raw, k, "rc_throttle"), std::nearbyint(2000.0 + 2000.0 * u)) << k;
    ++compared;
  }
  EXPECT_EQ(compared, packs);
  fs::remove_all(dir);
}

TEST(RawPipelineCli, DecodeWithOnePercentCorruptionCountsTheErrors) {
  const fs::path dir = fresh_dir("raw_corrupt");
  simulate(dir, 1, 0.01, 30.0);
  const CliResult r = run_quadnav("decode " + (dir / "sim" / "raw.bin").string() + " --out " + (dir / "dec").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node sim = YAML::LoadFile((dir / "sim" / "summary.json").string());
  const YAML::Node err = YAML::LoadFile((dir / "dec" / "errors.json").string());
  const auto packs = sim["telemetry"]["packs"].as<std::uint64_t>();
  const auto damaged = sim["telemetry"]["corrupted_bytes"].as<std::uint64_t>();
  const auto bytes = err["bytes"].as<std::uint64_t>();
  EXPECT_EQ(bytes, 60 * packs);
  EXPECT_NEAR(static_cast<double>(damaged), 0.01 * static_cast<double>(bytes), 5.0 * std::sqrt(0.01 * static_cast<double>(bytes)));
  EXPECT_TRUE(err["bytes_accounted"].as<bool>());
  const YAML::Node d = err["decoder_errors"];
  const auto bad_header = d["bad_header_bytes"].as<std::uint64_t>();
  const auto truncated = d["truncated_frames"].as<std::uint64_t>();
  const auto unknown = d["unknown_address"].as<std::uint64_t>();
  const auto out_of_format = d["value_out_of_format"].as<std::uint64_t>();
  // Every byte is accounted for once (docs/telemetry.md).
  EXPECT_EQ(bytes, 3 * (err["frames_ok"].as<std::uint64_t>() + unknown + out_of_format) +
                       d["truncated_bytes"].as<std::uint64_t>() + bad_header);
  EXPECT_GT(bad_header, 0u);
  EXPECT_GT(truncated, 0u);
  EXPECT_GT(unknown, 0u);
  EXPECT_GT(out_of_format, 0u);
  // A damaged byte costs at most its own frame (resynchronisation on the next header).
  const auto frames_ok = err["frames_ok"].as<std::uint64_t>();
  EXPECT_GE(frames_ok + damaged, 20 * packs);
  EXPECT_LE(frames_ok, 20 * packs);
  EXPECT_EQ(err["packs"]["records"].as<std::uint64_t>() + err["packs"]["lost"].as<std::uint64_t>(), packs);
  std::uint64_t missing = 0;
  for (const auto& kv : err["missing_per_address"]) missing += kv.second.as<std::uint64_t>();
  EXPECT_EQ(missing, 20 * err["packs"]["records"].as<std::uint64_t>() - err["packs"]["frames_accepted"].as<std::uint64_t>());
  // The command line reports the same counts.
  EXPECT_NE(r.output.find(std::to_string(bad_header) + " bad-header bytes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::to_string(truncated) + " truncated frames"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(RawPipelineCli, CalibrateTurnsTheCountsIntoTheSimulatedSiValues) {
  const fs::path dir = fresh_dir("raw_calibrate");
  simulate(dir, 1, 0.0, 10.0);
  ASSERT_EQ(run_quadnav("-q decode " + (dir / "sim" / "raw.bin").string() + " --out " + (dir / "dec").string()).exit_code, 0);
  write_file(dir / "calib.yaml", sim_calibration_yaml(0.0));
  const CliResult r = run_quadnav("calibrate " + (dir / "dec" / "raw.csv").string() + " --calib " +
                                  (dir / "calib.yaml").string() + " --out " + (dir / "cal").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rejected:"), std::string::npos) << r.output;
  const io::CsvTable cal = io::read_csv((dir / "cal" / "sensors.csv").string());
  require_columns(cal, {"t_s", "gyro_x_rad_s", "acc_z_m_s2", "mag_x_norm", "ir_x1_m", "ir_z1_m", "ir_z2_m"});
  const io::CsvTable sensors = io::read_csv((dir / "sim" / "sensors.csv").string());
  // The SI values come back within half a count of the simulated ones they were made from.
  std::size_t cur = 0, checked = 0;
  long last = -1;
  const char* gyro_si[3] = {"gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"};
  for (std::size_t k = 0; k < cal.rows.size(); ++k) {
    const long s = latest(sensors, cell(cal, k, "t_s"), "gyro_x_rad_s", cur, last);
    if (s < 0 || std::isnan(cell(cal, k, "gyro_x_rad_s"))) continue;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(cell(cal, k, gyro_si[i]) - cell(sensors, static_cast<std::size_t>(s), gyro_si[i])),
                0.5 * kGyroScale[i] + 1e-12);
    }
    const double n = std::hypot(cell(cal, k, "mag_x_norm"), cell(cal, k, "mag_y_norm"), cell(cal, k, "mag_z_norm"));
    EXPECT_NEAR(n, 1.0, 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
  const YAML::Node j = YAML::LoadFile((dir / "cal" / "calibration.json").string());
  EXPECT_EQ(j["rows_in"].as<std::uint64_t>(), cal.rows.size());
  // The take-off from 0.3 m: Z1's GP2Y0A700K0F curve reads below its 1 m range, clipped or gated.
  EXPECT_GT(j["addresses"]["ir_z1"]["clipped"].as<std::uint64_t>() + j["ir"]["ir_z1"]["out_of_range"].as<std::uint64_t>(), 50u);
  fs::remove_all(dir);
}

TEST(RawPipelineCli, BadInputExitsWithTwoAndWritesNothing) {
  const fs::path dir = fresh_dir("raw_bad");
  CliResult r = run_quadnav("decode " + (dir / "missing.bin").string() + " --out " + (dir / "o1").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.bin"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o1"));
  write_file(dir / "text.bin", "this is no downlink stream\n");  // every byte has its MSB clear
  r = run_quadnav("decode " + (dir / "text.bin").string() + " --out " + (dir / "o2").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o2"));

  write_file(dir / "raw.csv", "t_s,gyro_x,gyro_y,gyro_z\n0.0,512,512,512\n");
  write_file(dir / "bad.yaml", "static_segment:\n  mode: none\ngyro:\n  zero_count: [1, 2, 3]\n");
  r = run_quadnav("calibrate " + (dir / "raw.csv").string() + " --calib " + (dir / "bad.yaml").string() + " --out " +
                  (dir / "o3").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("zero_count"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:4"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o3"));
  r = run_quadnav("calibrate " + (dir / "nope.csv").string() + " --out " + (dir / "o4").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o4"));

  write_file(dir / "pairs.csv", "counts,distance_m\n500,1.8\n");
  r = run_quadnav("fit ir " + (dir / "pairs.csv").string() + " --type gp2y0a700k0f");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("raw_counts"), std::string::npos) << r.output;
  r = run_quadnav("fit ir " + (dir / "pairs.csv").string() + " --type gp2y0a21");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// The checked downlink (telemetry.downlink_check: crc7, decode --check crc7; docs/telemetry.md).

/// The raw.csv rows as cells (t_s first), by row.
std::vector<std::vector<std::string>> csv_cells(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(slurp(p));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

TEST(RawPipelineCli, CheckedDownlinkDecodesToTheSameCountsAndNoWrongValueAtOnePercent) {
  const fs::path dir = fresh_dir("raw_crc7");
  for (const char* run : {"thesis", "crc7", "crc7_damaged", "thesis_damaged"}) fs::create_directories(dir / run);
  simulate(dir / "thesis", 1, 0.0, 20.0);
  simulate(dir / "crc7", 1, 0.0, 20.0, "crc7");
  simulate(dir / "crc7_damaged", 1, 0.01, 20.0, "crc7");
  simulate(dir / "thesis_damaged", 1, 0.01, 20.0);
  const auto decode = [&](const std::string& run, const std::string& check) {
    return run_quadnav("decode " + (dir / run / "sim" / "raw.bin").string() + " --check " + check + " --out " +
                       (dir / run / "dec").string());
  };
  ASSERT_EQ(decode("thesis", "none").exit_code, 0);
  const CliResult r = decode("crc7", "crc7");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("check (crc7): 0 frames failed"), std::string::npos) << r.output;
  // Same flight, same counts: raw.csv identical byte for byte; the bytes are 80 a pack.
  EXPECT_EQ(slurp(dir / "crc7" / "dec" / "raw.csv"), slurp(dir / "thesis" / "dec" / "raw.csv"));
  const YAML::Node sim = YAML::LoadFile((dir / "crc7" / "sim" / "summary.json").string());
  EXPECT_EQ(sim["telemetry"]["downlink_check"].as<std::string>(), "crc7");
  const YAML::Node err = YAML::LoadFile((dir / "crc7" / "dec" / "errors.json").string());
  EXPECT_EQ(err["downlink_check"].as<std::string>(), "crc7");
  EXPECT_EQ(err["bytes"].as<std::uint64_t>(), 80 * sim["telemetry"]["packs"].as<std::uint64_t>());
  EXPECT_EQ(err["decoder_errors"]["check_failed"].as<std::uint64_t>(), 0u);
  EXPECT_FALSE(YAML::LoadFile((dir / "thesis" / "dec" / "errors.json").string())["downlink_check"]);

  // 1 % damage: compare every cell with the clean decode. With the check a damaged frame is
  // dropped (an empty cell); without it about a fifth of them arrive as wrong values.
  ASSERT_EQ(decode("crc7_damaged", "crc7").exit_code, 0);
  ASSERT_EQ(decode("thesis_damaged", "none").exit_code, 0);
  const auto clean = csv_cells(dir / "thesis" / "dec" / "raw.csv");
  std::size_t wrong[2] = {0, 0}, empty[2] = {0, 0};
  int i = 0;
  for (const char* run : {"crc7_damaged", "thesis_damaged"}) {
    const auto got = csv_cells(dir / run / "dec" / "raw.csv");
    ASSERT_EQ(got.size(), clean.size()) << run;  // positions kept: every pack has its row
    for (std::size_t row = 0; row < got.size(); ++row) {
      ASSERT_EQ(got[row].size(), clean[row].size()) << run << " row " << row;
      for (std::size_t c = 0; c < got[row].size(); ++c) {
        if (got[row][c].empty()) {
          ++empty[i];
        } else if (got[row][c] != clean[row][c]) {
          ++wrong[i];
        }
      }
    }
    ++i;
  }
  std::printf("[ figure ] 20 s flight, 1 %% damage: crc7 %zu wrong cells, %zu empty; thesis %zu wrong, %zu empty\n",
              wrong[0], empty[0], wrong[1], empty[1]);
  EXPECT_LE(wrong[0], 2u);  // expected < 0.05: two damaged bytes in one frame and a matching check
  EXPECT_GT(wrong[1], 100u);
  const YAML::Node d = YAML::LoadFile((dir / "crc7_damaged" / "dec" / "errors.json").string());
  EXPECT_GT(d["decoder_errors"]["check_failed"].as<std::uint64_t>(), 300u);
  EXPECT_TRUE(d["bytes_accounted"].as<bool>());
  fs::remove_all(dir);
}

// Bad input of the checked downlink (issue 14 item 7): each case its exit code and a fragment of
// the message; nothing written.
TEST(RawPipelineCli, CheckedDownlinkBadInputTable) {
  const fs::path dir = fresh_dir("raw_crc7_bad");
  for (const char* run : {"thesis", "crc7"}) fs::create_directories(dir / run);
  simulate(dir / "thesis", 1, 0.0, 2.0);
  simulate(dir / "crc7", 1, 0.0, 2.0, "crc7");
  const std::string thesis = (dir / "thesis" / "sim" / "raw.bin").string();
  const std::string checked = (dir / "crc7" / "sim" / "raw.bin").string();
  struct Case {
    std::string args;
    int exit_code;
    std::string fragment;
  };
  const Case cases[] = {
      {"decode " + thesis + " --check crc8", 2, "--check"},
      {"decode " + thesis + " --check", 2, "--check"},
      {"decode " + thesis + " --check crc7", 2, "a thesis-format log needs --check none"},
      {"decode " + checked + " --check none", 0, "decode it with --check crc7"},  // decodes, with a note
  };
  int n = 0;
  for (const Case& c : cases) {
    const fs::path out = dir / ("out" + std::to_string(n++));
    const CliResult r = run_quadnav(c.args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(fs::exists(out), c.exit_code == 0) << c.args;
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// fit: synthetic measurements with known constants; the printed YAML must hold them.

/// Dithered rounding to whole counts (uniform +-0.5 count before rounding), deterministic.
struct Dither {
  std::mt19937_64 gen{42};
  double operator()(double v) {
    const double u = static_cast<double>(gen() >> 11) * (1.0 / 9007199254740992.0);
    return std::nearbyint(v + u - 0.5);
  }
};

/// Appends ",v" (a helper: GCC 12 warns falsely about `"," + std::to_string(v)`).
void put(std::string& row, double v) {
  row += ',';
  row += std::to_string(v);
}

std::string raw_header() {
  return "t_s,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ir_x1,ir_x2,ir_y1,ir_y2,ir_z1,ir_z2,gyro_x,gyro_y,gyro_z,battery,"
         "rc_throttle,rc_roll,rc_pitch,rc_yaw\n";
}

TEST(RawPipelineCli, FitIrRecoversTheCurveItWasMadeWith) {
  const fs::path dir = fresh_dir("fit_ir");
  const double a = 880.0, b = -0.031;  // not the App. C values
  Dither dither;
  std::string csv = "distance_m,raw_counts\n";
  for (int i = 0; i < 15; ++i) {
    const double d = 1.0 + 0.3 * i;
    for (int j = 0; j < 200; ++j) csv += std::to_string(d) + "," + std::to_string(dither(a / (d - b))) + "\n";
  }
  write_file(dir / "pairs.csv", csv);
  const CliResult r = run_quadnav("fit ir " + (dir / "pairs.csv").string() + " --type gp2y0a700k0f --out " +
                                  (dir / "ir.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node y = YAML::Load(r.output);  // the diagnostics are comments: the output pastes as is
  const double fa = y["ir"]["gp2y0a700k0f"]["a_count_m"].as<double>();
  const double fb = y["ir"]["gp2y0a700k0f"]["b_m"].as<double>();
  EXPECT_NEAR(fa, a, 0.01 * a);
  EXPECT_NEAR(fb, b, 0.01 * std::abs(b));
  EXPECT_EQ(slurp(dir / "ir.yaml"), r.output);
  // The snippet pastes into a calibration file: calibrate accepts it and uses the fitted curve.
  write_file(dir / "calib.yaml", r.output + "static_segment:\n  mode: none\n");
  write_file(dir / "raw.csv", "t_s,ir_x1\n0.0,400\n");
  const CliResult c = run_quadnav("calibrate " + (dir / "raw.csv").string() + " --calib " + (dir / "calib.yaml").string() +
                                  " --out " + (dir / "cal").string());
  EXPECT_EQ(c.exit_code, 0) << c.output;
  fs::remove_all(dir);
}

TEST(RawPipelineCli, FitMagThrottleRecoversTheMotorsField) {
  const fs::path dir = fresh_dir("fit_mag");
  const double poly[3][3] = {{-40.0, 12.0, 0.0}, {20.0, -8.0, 0.0}, {-90.0, 5.0, 0.0}};  // [c2, c1, c0] counts
  const double base[3] = {1200.0, -300.0, 1500.0};
  Dither dither;
  std::string csv = raw_header();
  const int n = 12000;  // 0 -> 1 -> 0 over 120 s at 100 Hz
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    const double u = k < n / 2 ? static_cast<double>(k) / (n / 2) : static_cast<double>(n - k) / (n / 2);
    std::string row = std::to_string(t);
    row += ",512,512,412";
    for (int i = 0; i < 3; ++i) put(row, dither(base[i] + (poly[i][0] * u + poly[i][1]) * u + poly[i][2]));
    row += ",,,,,,,512,512,512,700";
    put(row, std::nearbyint(2000.0 + 2000.0 * u));
    row += ",3000,3000,3000\n";
    csv += row;
  }
  write_file(dir / "sweep.csv", csv);
  const CliResult r = run_quadnav("fit mag-throttle " + (dir / "sweep.csv").string() + " --baseline-counts 1200,-300,1500");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node y = YAML::Load(r.output);
  const char* keys[3] = {"throttle_poly_x_counts", "throttle_poly_y_counts", "throttle_poly_z_counts"};
  for (int i = 0; i < 3; ++i) {
    const auto c = y["magnetometer"][keys[i]].as<std::vector<double>>();
    ASSERT_EQ(c.size(), 3u);
    for (const double u : {0.25, 0.5, 1.0}) {
      const double want = (poly[i][0] * u + poly[i][1]) * u + poly[i][2];
      const double got = (c[0] * u + c[1]) * u + c[2];
      EXPECT_NEAR(got, want, 0.01 * std::abs(poly[i][0] + poly[i][1])) << keys[i] << " at u = " << u;
    }
  }
  // Only a segment: the rising half alone gives the same curve.
  const CliResult half = run_quadnav("-q fit mag-throttle " + (dir / "sweep.csv").string() +
                                     " --baseline-counts 1200,-300,1500 --to-s 60");
  ASSERT_EQ(half.exit_code, 0) << half.output;
  const auto cx = YAML::Load(half.output)["magnetometer"]["throttle_poly_x_counts"].as<std::vector<double>>();
  EXPECT_NEAR(cx[0] + cx[1] + cx[2], poly[0][0] + poly[0][1], 0.5);
  fs::remove_all(dir);
}

/// A static, level log square to the wall at `heading_deg` in the App. C room (4.05 x 3.82 m,
/// psi_room 87 deg), inclination `incl_deg`, the vehicle at (x, y) and `h` m above the floor.
std::string static_log(double incl_deg, double x, double y, double h) {
  const double field = 2000.0, inc = incl_deg * kPi / 180.0, psi = 87.0 * kPi / 180.0;
  // Body field of a level vehicle whose x axis points along the room's x axis (heading psi_room
  // from magnetic north, docs/conventions.md), plus the App. C offsets at zero throttle.
  const double m[3] = {field * std::cos(psi) * std::cos(inc) - 2.90, -field * std::sin(psi) * std::cos(inc) + 1.52,
                       field * std::sin(inc) - 3.30};
  // Ranges from each sensor's face: App. C offsets 0.04 m (horizontal) and 0.01 m (vertical).
  const double range[6] = {4.05 - x - 0.04, x - 0.04, 3.82 - y - 0.04, y - 0.04, h - 0.01, h - 0.01};
  const double a[6] = {905.65, 905.65, 905.65, 905.65, 905.65, 207.62};  // z2: the GP2Y0A02YK
  const double b[6] = {-0.015, -0.015, -0.015, -0.015, -0.015, -0.0382};
  Dither dither;
  std::string csv = raw_header();
  for (int k = 0; k < 1000; ++k) {
    std::string row = std::to_string(0.01 * k);
    for (const double v : {512.0, 512.0, 412.0}) put(row, dither(v));
    for (const double v : m) put(row, dither(v));
    for (int i = 0; i < 6; ++i) put(row, std::nearbyint(a[i] / (range[i] - b[i])));
    for (const double v : {512.0, 512.0, 512.0}) put(row, dither(v));
    row += ",700,2000,3000,3000,3000\n";
    csv += row;
  }
  return csv;
}

TEST(RawPipelineCli, FitInclinationFromAStaticSegment) {
  const fs::path dir = fresh_dir("fit_incl");
  write_file(dir / "static.csv", static_log(63.0, 1.2, 1.5, 1.2));
  const CliResult r = run_quadnav("fit inclination " + (dir / "static.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(YAML::Load(r.output)["magnetometer"]["inclination_deg"].as<double>(), 63.0, 0.05) << r.output;
  // The same on a given segment.
  const CliResult s = run_quadnav("-q fit inclination " + (dir / "static.csv").string() + " --from-s 2 --to-s 8");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  EXPECT_NEAR(YAML::Load(s.output)["magnetometer"]["inclination_deg"].as<double>(), 63.0, 0.05) << s.output;
  fs::remove_all(dir);
}

TEST(RawPipelineCli, FitRoomFromAStaticMeasurementSquareToAWall) {
  const fs::path dir = fresh_dir("fit_room");
  write_file(dir / "static.csv", static_log(60.0, 1.2, 1.5, 1.2));
  const CliResult r = run_quadnav("fit room " + (dir / "static.csv").string() + " --heading-deg 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node y = YAML::Load(r.output)["room"];
  EXPECT_NEAR(y["x_room_m"].as<double>(), 4.05, 0.01) << r.output;
  EXPECT_NEAR(y["y_room_m"].as<double>(), 3.82, 0.01) << r.output;
  EXPECT_FALSE(y["z_room_m"]);  // no upward sensor on the real vehicle
  EXPECT_NEAR(y["psi_room_deg"].as<double>(), 87.0, 0.2) << r.output;
  EXPECT_EQ(run_quadnav("fit room " + (dir / "static.csv").string() + " --heading-deg 45").exit_code, 2);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// End to end (issue 5, item 5).

/// Mean over the IR channels of (simulated SI range - raw-path range at the same time): the
/// calibration flight's measurement of the IR preprocessing bias.
double measured_ir_bias_m(const io::CsvTable& si, const io::CsvTable& raw_path) {
  double sum = 0.0;
  std::size_t n = 0;
  const std::size_t ts = *si.column("t_s"), tr = *raw_path.column("t_s");
  for (const char* ch : {"ir_x1_m", "ir_x2_m", "ir_y1_m", "ir_y2_m", "ir_z1_m", "ir_z2_m"}) {
    const std::size_t cs = *si.column(ch), cr = *raw_path.column(ch);
    std::vector<std::pair<double, double>> series;  // raw-path (t, range)
    for (const auto& row : raw_path.rows) {
      if (!std::isnan(row[cr])) series.emplace_back(row[tr], row[cr]);
    }
    std::size_t j = 0;
    for (const auto& row : si.rows) {
      if (std::isnan(row[cs])) continue;
      const double t = row[ts];
      while (j + 1 < series.size() && series[j + 1].first < t) ++j;
      if (j + 1 >= series.size() || series[j].first > t) continue;
      const auto& [t0, r0] = series[j];
      const auto& [t1, r1] = series[j + 1];
      if (t1 - t0 > 0.03) continue;  // a gap: no raw-path value here
      sum += row[cs] - (r0 + (r1 - r0) * (t - t0) / (t1 - t0));
      ++n;
    }
  }
  EXPECT_GT(n, 10000u);
  std::cout << "[ end to end ] IR bias from " << n << " (simulated, raw-path) range pairs\n";
  return sum / static_cast<double>(n);
}

struct Scores {
  double position_m;
  double attitude_rad;
};

Scores estimate(const fs::path& sensors_csv, const fs::path& truth_csv, const fs::path& config, const fs::path& out) {
  const CliResult r = run_quadnav("-q estimate " + sensors_csv.string() + " --reference " + truth_csv.string() +
                                  " --filter full --config " + config.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node j = YAML::LoadFile((out / "summary.json").string());
  return {j["rmse_summary"]["position_m"].as<double>(), j["rmse_summary"]["attitude_total_rad"].as<double>()};
}

TEST(RawPipelineCli, EndToEndWithOnePercentCorruptionIsWithin1p5xOfTheCleanSiSensors) {
  const fs::path dir = fresh_dir("raw_end_to_end");
  // The estimator's innovation gate is on for both runs: the 16-bit magnetometer fields accept
  // every bit pattern, so a damaged byte there is a wild field vector only a gate can catch.
  write_file(dir / "estimate.yaml", "full:\n  gate: true\n");

  // 1. Calibration flight (another seed, no damage): the IR preprocessing's bias against the
  //    simulated ranges, as a user measures it against a known distance (docs/calibration.md).
  const fs::path cal_dir = dir / "calibration_flight";
  fs::create_directories(cal_dir);
  simulate(cal_dir, 2, 0.0);
  ASSERT_EQ(run_quadnav("-q decode " + (cal_dir / "sim" / "raw.bin").string() + " --out " + (cal_dir / "dec").string()).exit_code, 0);
  write_file(cal_dir / "calib.yaml", sim_calibration_yaml(0.0));
  ASSERT_EQ(run_quadnav("-q calibrate " + (cal_dir / "dec" / "raw.csv").string() + " --calib " +
                        (cal_dir / "calib.yaml").string() + " --out " + (cal_dir / "cal").string())
                .exit_code,
            0);
  const double bias_m = measured_ir_bias_m(io::read_csv((cal_dir / "sim" / "sensors.csv").string()),
                                           io::read_csv((cal_dir / "cal" / "sensors.csv").string()));
  // The maximum reads short by about one sigma of the 0.1 m update noise (docs/calibration.md).
  EXPECT_GT(bias_m, 0.07);
  EXPECT_LT(bias_m, 0.12);

  // 2. The flight: bytes with 1 % damage -> decode -> calibrate -> estimate.
  const fs::path f = dir / "flight";
  fs::create_directories(f);
  simulate(f, 1, 0.01);
  const CliResult dec = run_quadnav("-q decode " + (f / "sim" / "raw.bin").string() + " --out " + (f / "dec").string());
  ASSERT_EQ(dec.exit_code, 0) << dec.output;
  write_file(f / "calib.yaml", sim_calibration_yaml(bias_m));
  const CliResult cal = run_quadnav("-q calibrate " + (f / "dec" / "raw.csv").string() + " --calib " +
                                    (f / "calib.yaml").string() + " --out " + (f / "cal").string());
  ASSERT_EQ(cal.exit_code, 0) << cal.output;
  const Scores raw = estimate(f / "cal" / "sensors.csv", f / "sim" / "truth.csv", dir / "estimate.yaml", f / "est_raw");
  const Scores si = estimate(f / "sim" / "sensors.csv", f / "sim" / "truth.csv", dir / "estimate.yaml", f / "est_si");

  const YAML::Node err = YAML::LoadFile((f / "dec" / "errors.json").string());
  const YAML::Node sim = YAML::LoadFile((f / "sim" / "summary.json").string());
  std::cout << "[ end to end ] IR bias measured on the calibration flight: " << bias_m << " m\n"
            << "[ end to end ] damaged bytes " << sim["telemetry"]["corrupted_bytes"].as<std::uint64_t>() << " of "
            << err["bytes"].as<std::uint64_t>() << "; packs " << err["packs"]["complete"].as<std::uint64_t>()
            << " complete, " << err["packs"]["partial"].as<std::uint64_t>() << " partial\n"
            << "[ end to end ] clean SI sensors: position RMSE " << si.position_m << " m, attitude RMSE "
            << si.attitude_rad * 180.0 / kPi << " deg\n"
            << "[ end to end ] raw path, 1 % damage: position RMSE " << raw.position_m << " m, attitude RMSE "
            << raw.attitude_rad * 180.0 / kPi << " deg\n"
            << "[ end to end ] ratios: position " << raw.position_m / si.position_m << ", attitude "
            << raw.attitude_rad / si.attitude_rad << "\n";
  RecordProperty("ir_bias_m", std::to_string(bias_m));
  RecordProperty("si_position_rmse_m", std::to_string(si.position_m));
  RecordProperty("si_attitude_rmse_deg", std::to_string(si.attitude_rad * 180.0 / kPi));
  RecordProperty("raw_position_rmse_m", std::to_string(raw.position_m));
  RecordProperty("raw_attitude_rmse_deg", std::to_string(raw.attitude_rad * 180.0 / kPi));
  EXPECT_GT(err["decoder_errors"]["truncated_frames"].as<std::uint64_t>(), 1000u);  // the damage was there
  EXPECT_LE(raw.position_m, 1.5 * si.position_m);
  EXPECT_LE(raw.attitude_rad, 1.5 * si.attitude_rad);
  EXPECT_LT(si.position_m, 0.1);  // and the reference itself is a working estimate
  fs::remove_all(dir);
}

}  // namespace
}  // namespace quadnav::testing
