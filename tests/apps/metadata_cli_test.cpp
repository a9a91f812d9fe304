// Log metadata travels with the log (issue 13 item 2, docs/log-format.md): simulate writes it,
// estimate, observe, report and export read it, and a command-line or config value that
// contradicts it is an error naming both places, or an override that is reported.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// A 6 x 5 x 3 m room: nothing like the App. A-2 default of 4 x 4 x 4 m.
constexpr const char* kRoomScenario = R"(name: room-6x5
duration_s: 12
room: {x_room_m: 6.0, y_room_m: 5.0, z_room_m: 3.0}
initial: {position_ned_m: [3.0, 2.5, -0.3]}
trajectory:
  waypoints:
    - {t_s: 0, x_m: 3.0, y_m: 2.5, z_m: -0.3, psi_deg: 0}
    - {t_s: 5, x_m: 3.0, y_m: 2.5, z_m: -1.5, psi_deg: 0}
    - {t_s: 11, x_m: 4.2, y_m: 3.0, z_m: -1.5, psi_deg: 0}
)";

class MetadataCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("metadata"));
    write_file(*dir_ / "room.yaml", kRoomScenario);
    const CliResult r = run_quadnav("-q simulate " + (*dir_ / "room.yaml").string() + " --out " + (*dir_ / "sim").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string sim(const std::string& name) { return (*dir_ / "sim" / name).string(); }
  static std::string estimate(const std::string& extra, const std::string& out) {
    return "estimate " + sim("sensors.csv") + " --reference " + sim("truth.csv") + " " + extra + " --out " +
           (*dir_ / out).string();
  }
  static fs::path* dir_;
};
fs::path* MetadataCli::dir_ = nullptr;

double position_rmse(const std::string& output) {
  const auto at = output.find("position RMSE ");
  return at == std::string::npos ? -1.0 : std::stod(output.substr(at + 14));
}

TEST_F(MetadataCli, EstimateUsesTheRoomOfTheLog) {
  // Before the metadata, this log was estimated in a 4 x 4 m room: 0.92 m RMSE, exit 0.
  const CliResult r = run_quadnav(estimate("", "est"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("setup from the log's metadata"), std::string::npos) << r.output;
  const double rmse = position_rmse(r.output);
  std::printf("figure: 6 x 5 m room, the log's metadata: position RMSE %.3f m\n", rmse);
  EXPECT_GT(rmse, 0.0);
  EXPECT_LT(rmse, 0.08) << r.output;
  const std::string summary = read_file(*dir_ / "est" / "summary.json");
  EXPECT_NE(summary.find("\"room_m\": [6, 5, 3]"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"metadata\": \"" + sim("meta.yaml") + "\""), std::string::npos) << summary;
}

TEST_F(MetadataCli, AContradictingConfigIsAnErrorNamingBoth) {
  write_file(*dir_ / "room4.yaml", "# the App. A-2 room\nroom:\n  x_room_m: 4.0\n");
  const std::string cfg = (*dir_ / "room4.yaml").string();
  CliResult r = run_quadnav(estimate("--config " + cfg, "conflict"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(cfg + ":3"), std::string::npos) << r.output;               // the config's key
  EXPECT_NE(r.output.find(sim("meta.yaml") + ":"), std::string::npos) << r.output;   // the metadata's
  EXPECT_NE(r.output.find("room.x_room_m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(*dir_ / "conflict" / "estimate.csv")) << "nothing half-written";
  // Asked for, the config's value is used and the run says so (in the output and summary.json).
  r = run_quadnav(estimate("--config " + cfg + " --override-metadata", "override"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("override: " + cfg + ":3 (room.x_room_m) = 4 used over"), std::string::npos) << r.output;
  EXPECT_GT(position_rmse(r.output), 0.3) << "the wrong room costs position accuracy";
  EXPECT_NE(read_file(*dir_ / "override" / "summary.json").find("\"overrides\": [\""), std::string::npos);
  // A config that agrees with the metadata is fine.
  write_file(*dir_ / "room6.yaml", "room:\n  x_room_m: 6.0\n  y_room_m: 5\n");
  r = run_quadnav(estimate("--config " + (*dir_ / "room6.yaml").string(), "agree"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("override"), std::string::npos) << r.output;
}

TEST_F(MetadataCli, WithoutMetadataTheRunSaysWhatItAssumed) {
  const fs::path bare = *dir_ / "bare";
  fs::create_directories(bare);
  fs::copy_file(sim("sensors.csv"), bare / "sensors.csv", fs::copy_options::overwrite_existing);
  const CliResult r = run_quadnav("estimate " + (bare / "sensors.csv").string() + " --reference " + sim("truth.csv") +
                                  " --out " + (bare / "est").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("note: no log metadata (looked for " + (bare / "meta.yaml").string()), std::string::npos)
      << r.output;
  EXPECT_NE(read_file(bare / "est" / "summary.json").find("\"metadata\": null"), std::string::npos);
  // The same log with its metadata given explicitly (--meta) is estimated in its room.
  const CliResult m = run_quadnav("estimate " + (bare / "sensors.csv").string() + " --reference " + sim("truth.csv") +
                                  " --meta " + sim("meta.yaml") + " --out " + (bare / "est2").string());
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_LT(position_rmse(m.output), 0.08) << m.output;
}

TEST_F(MetadataCli, IrSensorsTheLogDoesNotHaveAreAnError) {
  // A log with X1, Y1 and Z1 only (the scenario disables the others).
  write_file(*dir_ / "three.yaml", std::string(kRoomScenario) +
                                       "sensors:\n  ir:\n    X2: {enabled: false}\n    Y2: {enabled: false}\n"
                                       "    Z2: {enabled: false}\n");
  CliResult r = run_quadnav("-q simulate " + (*dir_ / "three.yaml").string() + " --out " + (*dir_ / "three").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string log = (*dir_ / "three" / "sensors.csv").string();
  r = run_quadnav("estimate " + log + " --ir X1,X2 --out " + (*dir_ / "three" / "e").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("X2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("X1-Y1-Z1"), std::string::npos) << r.output;  // what the log has
  // By default the filter uses the sensors the log has.
  r = run_quadnav("estimate " + log + " --out " + (*dir_ / "three" / "e2").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(read_file(*dir_ / "three" / "e2" / "summary.json").find("\"ir\": \"X1-Y1-Z1\""), std::string::npos);
  // observe reads the logged flight's metadata too.
  r = run_quadnav("observe --trajectory " + (*dir_ / "three" / "truth.csv").string() + " --ir X1,Y2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("Y2"), std::string::npos) << r.output;
}

TEST_F(MetadataCli, ALogThatDisagreesWithItsMetadataIsRejected) {
  const fs::path d = *dir_ / "disagree";
  fs::create_directories(d);
  // The metadata of a log with six IR sensors beside a sensors.csv without ir_z2_m.
  const io::CsvTable t = io::read_csv(sim("sensors.csv"));
  std::string text;
  for (std::size_t c = 0; c + 1 < t.columns.size(); ++c) text += (c ? "," : "") + t.columns[c];
  text += "\n0,0,0,0,0,0,-9.8,1,0,0,2,2,2,2,1\n0.01,0,0,0,0,0,-9.8,1,0,0,2,2,2,2,1\n";
  write_file(d / "sensors.csv", text);
  fs::copy_file(sim("meta.yaml"), d / "meta.yaml", fs::copy_options::overwrite_existing);
  const CliResult r = run_quadnav("estimate " + (d / "sensors.csv").string() + " --out " + (d / "e").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("ir_z2_m"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("meta.yaml"), std::string::npos) << r.output;
  // A broken metadata file is an input error with its line.
  write_file(d / "meta.yaml", "quadnav_log_format: 1\nroom: {x_room_m: 6}\n");
  const CliResult b = run_quadnav("estimate " + (d / "sensors.csv").string() + " --out " + (d / "e").string());
  EXPECT_EQ(b.exit_code, 2) << b.output;
  EXPECT_NE(b.output.find((d / "meta.yaml").string() + ":2"), std::string::npos) << b.output;
}

TEST_F(MetadataCli, ReportAndExportReadTheRoomOfTheLog) {
  CliResult r = run_quadnav(estimate("", "for_report"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("report " + (*dir_ / "for_report").string() + " --no-pdf --out " + (*dir_ / "rep").string());
  if (r.exit_code == 0) {
    const std::string md = read_file(*dir_ / "rep" / "report.md");
    EXPECT_NE(md.find("Room 6 × 5 × 3 m (the log's metadata " + sim("meta.yaml") + ")"), std::string::npos) << md;
  } else {
    ADD_FAILURE() << r.output;
  }
  r = run_quadnav("report " + (*dir_ / "for_report").string() + " --room 4,4,4 --out " + (*dir_ / "rep2").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("contradicts the log's metadata"), std::string::npos) << r.output;
  r = run_quadnav("export " + (*dir_ / "for_report").string() + " --tum --out " + (*dir_ / "tum").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string tum = read_file(*dir_ / "tum" / "estimate.tum");
  EXPECT_NE(tum.find("# room 6 x 5 x 3 m"), std::string::npos) << tum.substr(0, 400);
}

TEST_F(MetadataCli, EstimateWindowReplaysOnlyItsRowsAndRefusesAnEmptyOne) {
  // --window FROM:TO keeps the rows in that span of the log's clock (summary.json's window_s);
  // `reference` takes the reference's span (here the whole flight). Bad windows are exit 2 with
  // the option's name, and nothing is written.
  const CliResult all = run_quadnav(estimate("", "win_all"));
  ASSERT_EQ(all.exit_code, 0) << all.output;
  const CliResult part = run_quadnav(estimate("--window 3:9", "win_part"));
  ASSERT_EQ(part.exit_code, 0) << part.output;
  EXPECT_NE(part.output.find("window 3 to 9 s of the log (--window 3:9)"), std::string::npos) << part.output;
  const std::string summary = read_file(*dir_ / "win_part" / "summary.json");
  EXPECT_NE(summary.find("\"window_s\": [3, 9]"), std::string::npos) << summary.substr(0, 400);
  const auto rows = [](const std::string& out) {
    const auto at = out.find(" rows (");
    const auto from = out.rfind(": ", at);
    return std::stoul(out.substr(from + 2, at - from - 2));
  };
  EXPECT_LT(rows(part.output), rows(all.output) / 2) << part.output;
  const CliResult ref = run_quadnav(estimate("--window reference", "win_ref"));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  EXPECT_EQ(rows(ref.output), rows(all.output)) << ref.output;
  for (const std::string bad : {"9:3", "100:", "3-9", "a:5"}) {
    const CliResult r = run_quadnav(estimate("--window " + bad, "win_bad"));
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--window"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(*dir_ / "win_bad")) << bad;
  }
}

}  // namespace
}  // namespace quadnav::testing
