// `quadnav simulate` from the outside: exit codes, messages, files (issue 2, items 6 and 7).

#include <filesystem>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

const char* kMinimal =
    "duration_s: 2.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n";

TEST(SimulateCli, DefaultFlightWritesAllFilesWithTheirSchema) {
  const fs::path dir = fresh_dir("default");
  const CliResult r = run_quadnav("simulate --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tracking error"), std::string::npos);
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  const auto truth = io::read_csv((dir / "out" / "truth.csv").string());
  EXPECT_EQ(truth.rows.size(), 6001u);
  EXPECT_TRUE(truth.skipped.empty());
  for (const char* col : {"t_s", "x_m", "y_m", "z_m", "u_m_s", "v_m_s", "w_m_s", "phi_rad", "theta_rad",
                          "psi_rad", "p_rad_s", "q_rad_s", "r_rad_s", "gyro_bias_x_rad_s", "acc_bias_z_m_s2"}) {
    EXPECT_TRUE(truth.column(col).has_value()) << col;
  }
  const auto cmds = io::read_csv((dir / "out" / "commands.csv").string());
  for (const char* col : {"U1_N", "U2_N", "U3_N", "U4_N_m", "omega_1_rad_s", "u_motor_4_V"}) {
    EXPECT_TRUE(cmds.column(col).has_value()) << col;
  }
  // No temporary left behind.
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    EXPECT_EQ(e.path().string().find(".part-"), std::string::npos) << e.path();
  }
}

TEST(SimulateCli, ScenarioFileIsFlown) {
  const fs::path dir = fresh_dir("file");
  write_file(dir / "s.yaml", kMinimal);
  const CliResult r = run_quadnav("simulate " + (dir / "s.yaml").string() + " --out " + (dir / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(io::read_csv((dir / "o" / "truth.csv").string()).rows.size(), 201u);
}

struct BadCase {
  const char* name;
  std::string yaml;
  std::string key;   // must appear in the message
  int line;          // must appear as file:line (0: no line check)
};
// gtest prints the case by its name (not as raw bytes) in failure messages.
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, ExitsWithCode2NamingFileKeyAndLineAndWritesNothing) {
  const BadCase& c = GetParam();
  const fs::path dir = fresh_dir(std::string("bad_") + c.name);
  const fs::path file = dir / "scenario.yaml";
  write_file(file, c.yaml);
  const fs::path out = dir / "out";
  const CliResult r = run_quadnav("simulate " + file.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(c.key), std::string::npos) << r.output;
  if (c.line > 0) {
    EXPECT_NE(r.output.find(file.string() + ":" + std::to_string(c.line)), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(out)) << "output written for a bad scenario";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadScenario,
    ::testing::Values(
        BadCase{"unknown_key", std::string(kMinimal) + "vehicle:\n  mass_kgg: 0.5\n", "vehicle.mass_kgg", 6},
        BadCase{"missing_key", "trajectory:\n  waypoints:\n    - {t_s: 0, x_m: 1, y_m: 1, z_m: -1}\n",
                "duration_s", 0},
        BadCase{"missing_waypoint_field", "duration_s: 1\ntrajectory:\n  waypoints:\n    - {t_s: 0, x_m: 1, y_m: 1}\n",
                "z_m", 4},
        BadCase{"wrong_type", std::string(kMinimal) + "seed: abc\n", "seed", 5},
        BadCase{"nan", std::string(kMinimal) + "vehicle:\n  arm_length_m: .nan\n", "vehicle.arm_length_m", 6},
        BadCase{"negative_mass", std::string(kMinimal) + "vehicle:\n  mass_kg: -0.53\n", "vehicle.mass_kg", 6},
        BadCase{"waypoint_outside_room",
                "duration_s: 1\ntrajectory:\n  waypoints:\n    - {t_s: 0, x_m: 1, y_m: 1, z_m: -1}\n"
                "    - {t_s: 5, x_m: 4.5, y_m: 1, z_m: -1}\n",
                "waypoints[1]", 5},
        BadCase{"zero_duration", "duration_s: 0\ntrajectory:\n  waypoints:\n    - {t_s: 0, x_m: 1, y_m: 1, z_m: -1}\n",
                "duration_s", 1},
        BadCase{"times_not_increasing",
                "duration_s: 1\ntrajectory:\n  waypoints:\n    - {t_s: 2, x_m: 1, y_m: 1, z_m: -1}\n"
                "    - {t_s: 1, x_m: 1, y_m: 1, z_m: -1}\n",
                "waypoints[1].t_s", 5},
        BadCase{"downlink_check", std::string(kMinimal) + "telemetry:\n  raw_bin: true\n  downlink_check: crc8\n",
                "telemetry.downlink_check", 7},
        BadCase{"syntax", "duration_s: [1\ntrajectory: 2\n", "YAML", 0}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

TEST(SimulateCli, MissingFileAndMissingOutAreBadInput) {
  const fs::path dir = fresh_dir("missing");
  CliResult r = run_quadnav("simulate " + (dir / "nope.yaml").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nope.yaml"), std::string::npos);
  r = run_quadnav("simulate");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos);
}

TEST(SimulateCli, FlyOnEstimateWritesEstimateCsvAndExitsZero) {
  const fs::path dir = fresh_dir("fly_on_estimate");
  write_file(dir / "s.yaml", kMinimal);
  const CliResult r =
      run_quadnav("simulate " + (dir / "s.yaml").string() + " --fly-on estimate --out " + (dir / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("estimation error"), std::string::npos) << r.output;
  const auto est = io::read_csv((dir / "o" / "estimate.csv").string());
  EXPECT_GT(est.rows.size(), 200u);  // 2 s flown after the 1 s hold, a row per sample time
  for (const char* col : {"t_s", "x_m", "psi_rad", "gyro_bias_z_rad_s", "sigma_x_m", "nis_mag", "nis_ir_z2"}) {
    EXPECT_TRUE(est.column(col).has_value()) << col;
  }
  // The run lasts the hold longer: 3 s of truth at 100 Hz, both ends.
  EXPECT_EQ(io::read_csv((dir / "o" / "truth.csv").string()).rows.size(), 301u);
  // --fly-on truth overrides a scenario's fly_on: estimate (and writes no estimate.csv).
  write_file(dir / "e.yaml", std::string(kMinimal) + "fly_on: estimate\n");
  const CliResult t = run_quadnav("simulate " + (dir / "e.yaml").string() + " --fly-on truth --out " + (dir / "t").string());
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_FALSE(fs::exists(dir / "t" / "estimate.csv"));
  EXPECT_EQ(io::read_csv((dir / "t" / "truth.csv").string()).rows.size(), 201u);
}

// --fly-on onboard: the flight computer's own navigation task flies a take-off to 1 m and a hold.
TEST(SimulateCli, FlyOnOnboardWritesTheOnboardEstimateAndItsScores) {
  const fs::path dir = fresh_dir("fly_on_onboard");
  write_file(dir / "s.yaml",
             "duration_s: 6.0\n"
             "trajectory:\n"
             "  waypoints:\n"
             "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3}\n"
             "    - {t_s: 3.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n");
  const CliResult r = run_quadnav("simulate " + (dir / "s.yaml").string() + " --fly-on onboard --out " + (dir / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("on the flight computer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("navigation at 10.31 Hz"), std::string::npos) << r.output;
  const auto est = io::read_csv((dir / "o" / "estimate.csv").string());
  EXPECT_NEAR(static_cast<double>(est.rows.size()), 6.1 * 10.31, 2.0);  // a row a navigation step
  for (const char* col : {"t_s", "x_m", "psi_rad", "sigma_z_m", "status_ir_z2"}) {
    EXPECT_TRUE(est.column(col).has_value()) << col;
  }
  const std::string summary = read_file(dir / "o" / "summary.json");
  EXPECT_NE(summary.find("\"fly_on\": \"onboard\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"mean_nees\""), std::string::npos) << summary;
  EXPECT_TRUE(fs::exists(dir / "o" / "meta.yaml"));
  EXPECT_FALSE(fs::exists(dir / "o" / "sensors.csv"));  // the onboard code reads ADC counts
  // The truth on its 100-Hz grid from power-on, the 0.1-s hold included.
  EXPECT_EQ(io::read_csv((dir / "o" / "truth.csv").string()).rows.size(), 611u);
  // The onboard task has no validity monitor: its validity cells are empty, and the report says
  // that nothing vouches for the estimate rather than calling it valid.
  const CliResult rep = run_quadnav("report " + (dir / "o").string() + " --no-pdf");
  ASSERT_EQ(rep.exit_code, 0) << rep.output;
  const std::string md = read_file(dir / "o" / "report" / "report.md");
  EXPECT_EQ(md.find("valid at every row"), std::string::npos) << md;
  EXPECT_NE(md.find("nothing in this run says whether the estimate can be trusted"), std::string::npos) << md;
}

TEST(SimulateCli, BadFlyOnValueExitsTwo) {
  const fs::path dir = fresh_dir("fly_on_bad");
  const CliResult r = run_quadnav("simulate --fly-on sideways --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--fly-on"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(SimulateCli, HelpExitsZero) {
  const CliResult r = run_quadnav("simulate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--out"), std::string::npos);
}

}  // namespace
}  // namespace quadnav::testing
