// `quadnav sense` end to end (issue 15 item 6): a simulated flight's sensors.csv and truth.csv
// in, the rangers of a setup sensed along the truth and merged into the log, which `quadnav
// estimate` then reads; the room of the log's metadata is used, and a setup room contradicting
// it is bad input naming both (exit 2, nothing written) unless --override-metadata.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/sensors_csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

const char* kSenseFlight =
    "duration_s: 2.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n"
    "    - {t_s: 2.0, x_m: 2.2, y_m: 1.9, z_m: -1.3}\n";

// A 2-s simulated flight in root/sim (its sensors.csv, truth.csv and meta.yaml: the 4 x 4 x 4 m room).
std::string simulate_short(const fs::path& root) {
  write_file(root / "s.yaml", kSenseFlight);
  const std::string sim = (root / "sim").string();
  const CliResult r = run_quadnav("-q simulate " + (root / "s.yaml").string() + " --out " + sim);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return sim;
}

TEST(SenseCli, MergesTheSetupsRangersIntoTheLogThatEstimateThenReads) {
  const fs::path root = fresh_dir("sense_cli");
  const std::string sim = simulate_short(root);
  CliResult r;
  // Only X1 and Z1, the X1 ranger moved 5 cm further forward.
  write_file(root / "setup.yaml",
             "seed: 5\nsensors:\n  ir:\n    X1: {offset_body_m: [0.09, 0.0, 0.0]}\n");
  const std::string out = (root / "sensed").string();
  r = run_quadnav("sense " + sim + "/truth.csv --log " + sim + "/sensors.csv --setup " + (root / "setup.yaml").string() +
                  " --ir X1,Z1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("X1:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the log's metadata"), std::string::npos) << r.output;  // no room in the setup
  const records::SensorLog given = records::read_sensor_log(sim + "/sensors.csv");
  const records::SensorLog sensed = records::read_sensor_log(out + "/sensors.csv");
  ASSERT_EQ(sensed.rows.size(), given.rows.size());
  int x1 = 0, y1_kept = 0;
  for (std::size_t k = 0; k < sensed.rows.size(); ++k) {
    EXPECT_EQ(sensed.rows[k].gyro_rad_s, given.rows[k].gyro_rad_s);
    x1 += sensed.rows[k].ir_m[0] ? 1 : 0;
    y1_kept += sensed.rows[k].ir_m[2] == given.rows[k].ir_m[2] ? 1 : 0;
  }
  EXPECT_GT(x1, 100);  // 70 Hz over 2 s
  EXPECT_EQ(y1_kept, static_cast<int>(sensed.rows.size()));  // a ranger not asked for is the log's
  const records::LogMetadata meta = records::read_metadata(out + "/meta.yaml");
  ASSERT_TRUE(meta.ir[0].has_value());
  EXPECT_DOUBLE_EQ(meta.ir[0]->offset_body_m.x(), 0.09);
  EXPECT_EQ(meta.source.tool, "quadnav sense");
  ASSERT_TRUE(meta.source.seed.has_value());
  EXPECT_EQ(*meta.source.seed, 5u);
  EXPECT_TRUE(fs::exists(out + "/summary.json"));
  r = run_quadnav("-q estimate " + out + "/sensors.csv --filter full --out " + out + "/est");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // Again into the same directory (the same command may rerun there), -q after the subcommand.
  r = run_quadnav("sense " + sim + "/truth.csv --log " + sim + "/sensors.csv --out " + out + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "");
}

TEST(SenseCli, ASetupRoomContradictingTheLogsMetadataIsBadInputNamingBoth) {
  const fs::path root = fresh_dir("sense_cli_room");
  const std::string sim = simulate_short(root);
  CliResult r;
  write_file(root / "setup.yaml", "room: {x_room_m: 5.0, y_room_m: 5.0, z_room_m: 3.0}\n");
  const std::string args = "sense " + sim + "/truth.csv --log " + sim + "/sensors.csv --setup " + (root / "setup.yaml").string();
  r = run_quadnav(args + " --out " + (root / "a").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("5 x 5 x 3 m"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4 x 4 x 4 m"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("meta.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root / "a" / "sensors.csv"));
  r = run_quadnav("-q " + args + " --override-metadata --out " + (root / "b").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(records::read_metadata((root / "b" / "meta.yaml").string()).room->z_room_m, 3.0);
  // Other bad input: an unknown sensor, a sensor the setup does not enable, an unknown setup key.
  r = run_quadnav(args + " --override-metadata --ir Q7 --out " + (root / "c").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  write_file(root / "off.yaml", "sensors:\n  ir:\n    X2: {enabled: false}\n");
  r = run_quadnav("sense " + sim + "/truth.csv --log " + sim + "/sensors.csv --setup " + (root / "off.yaml").string() +
                  " --ir X2 --out " + (root / "d").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("X2"), std::string::npos) << r.output;
  write_file(root / "bad.yaml", "duration_s: 3\n");
  r = run_quadnav("sense " + sim + "/truth.csv --log " + sim + "/sensors.csv --setup " + (root / "bad.yaml").string() +
                  " --out " + (root / "e").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("duration_s"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace quadnav::testing
