// `quadnav import ulog` end to end: the summary, exit code 2 on bad input naming the file and the
// byte offset with nothing written, a truncated log, the options' errors, -q, and an imported log
// that `quadnav estimate` takes with its metadata.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../apps/cli_helpers.hpp"
#include "ulog_bytes.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

const std::string kSample = std::string(QUADNAV_DATA_DIR) + "/px4/sample.ulg";
const std::string kSitl = std::string(QUADNAV_DATA_DIR) + "/px4/sample_logging_tagged_and_default_params.ulg";

bool have(const std::string& f) { return fs::exists(f); }

void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

TEST(ImportCli, SampleImportsAndPrintsItsSummary) {
  if (!have(kSample)) GTEST_SKIP() << kSample << " not found";
  const fs::path out = fresh_dir("import_sample") / "px4";
  const CliResult r = run_quadnav("import ulog " + kSample + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"ULog version 0, 65199 messages, 43 topic instances (15 with data)",
                        "gyro          sensor_combined            17070 of   17070 messages written\n",
                        "magnetometer  sensor_combined             6759 of   17070 messages written (10311 repeated",
                        "position      vehicle_local_position         0 of     678 messages written; rejected: 678 invalid",
                        "rows: sensors.csv 23829, reference.csv 6461; t = 0 is PX4 time 112574307 us",
                        "dropouts: 4 (119 ms lost)", "unused topics with data: actuator_outputs,",
                        "note: no downward distance_sensor"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  }
  for (const char* f : {"sensors.csv", "reference.csv", "meta.yaml", "import.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string json = read_file(out / "import.json");
  EXPECT_NE(json.find("\"dropout_ms\": 119"), std::string::npos) << json;
}

TEST(ImportCli, BadInputIsExitCode2NamingTheFileAndByteAndWritesNothing) {
  const fs::path dir = fresh_dir("import_bad");
  struct Case {
    const char* name;
    std::string bytes;
    std::string message;
  };
  UlogBytes size;
  size.format("t:uint64_t timestamp;float x;");
  size.add(0, 0, "t");
  const std::size_t at = size.offset();
  size.data(0, UlogBytes::le(std::uint64_t{5}));  // 8 bytes of a 12-byte format
  UlogBytes flags;
  flags.flag_bits(0, 0x04);
  UlogBytes type;
  type.format("t:uint64_t timestamp;vector3 v;");
  type.add(0, 0, "t");
  const Case cases[] = {
      {"csv", "t_s,gyro_x_rad_s\n0,0\n", "byte 0: not a ULog file"},
      {"size", size.str(), "byte " + std::to_string(at) + ": data message ('D') of topic 't' holds 8 bytes"},
      {"flags", flags.str(), "byte 16: unknown incompatible flag bits 0x04"},
      {"type", type.str(), "byte 16: unknown type 'vector3'"},
  };
  for (const Case& c : cases) {
    const fs::path in = dir / (std::string(c.name) + ".ulg");
    const fs::path out = dir / (std::string(c.name) + "_out");
    write_bytes(in, c.bytes);
    const CliResult r = run_quadnav("import ulog " + in.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find("quadnav: error: " + in.string() + ": " + c.message), std::string::npos)
        << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.name << ": the output directory was created";
  }
  // A log without sensor_combined: nothing to import.
  UlogBytes none;
  none.format("cpuload:uint64_t timestamp;float load;");
  none.add(0, 0, "cpuload");
  none.data(0, UlogBytes::le(std::uint64_t{1}) + UlogBytes::le(0.5f));
  write_bytes(dir / "none.ulg", none.str());
  const CliResult r = run_quadnav("import ulog " + (dir / "none.ulg").string() + " --out " + (dir / "none_out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'sensor_combined': no sensor_combined topic"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "none_out"));
  const CliResult missing = run_quadnav("import ulog " + (dir / "missing.ulg").string() + " --out " + dir.string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
}

TEST(ImportCli, TruncatedLogIsReadToItsLastWholeMessageAndSaysSo) {
  if (!have(kSitl)) GTEST_SKIP() << kSitl << " not found";
  const fs::path dir = fresh_dir("import_cut");
  std::ifstream in(kSitl, std::ios::binary);
  std::string bytes(1'000'003, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  write_bytes(dir / "cut.ulg", bytes);
  const CliResult r = run_quadnav("import ulog " + (dir / "cut.ulg").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("truncated: a message cut at byte "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bytes discarded)"), std::string::npos) << r.output;
  EXPECT_NE(read_file(dir / "out" / "import.json").find("\"truncations\": [{"), std::string::npos);
}

TEST(ImportCli, MagnetometerOptionsAndQuiet) {
  if (!have(kSitl)) GTEST_SKIP() << kSitl << " not found";
  const fs::path dir = fresh_dir("import_mag");
  CliResult r = run_quadnav("import ulog " + kSitl + " --out " + (dir / "m1").string() +
                            " --mag-topic sensor_mag --mag-instance 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "");  // -q after the subcommand
  EXPECT_NE(read_file(dir / "m1" / "meta.yaml").find("sensor_mag[1].x,y,z [gauss] x 100 -> uT"), std::string::npos);
  r = run_quadnav("import ulog " + kSitl + " --out " + (dir / "m2").string() + " --mag-topic sensor_mag --mag-instance 2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'--mag-instance': sensor_mag instance 2 is not in the log"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "m2"));
  r = run_quadnav("import ulog " + kSitl + " --out " + (dir / "m3").string() + " --mag-instance 256");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_quadnav("import ulog " + kSitl + " --out " + (dir / "m4").string() + " --mag-topic compass");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_quadnav("import " + kSitl + " --out " + (dir / "m5").string());  // no format named
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(ImportCli, ImportedLogRunsThroughTheAhrsWithItsMetadata) {
  if (!have(kSitl)) GTEST_SKIP() << kSitl << " not found";
  const fs::path dir = fresh_dir("import_estimate");
  ASSERT_EQ(run_quadnav("import ulog " + kSitl + " --out " + dir.string() + " -q").exit_code, 0);
  const CliResult r = run_quadnav("estimate " + (dir / "sensors.csv").string() + " --filter ahrs --config " +
                                  QUADNAV_SOURCE_DIR + "/configs/real-imu.yaml --reference " +
                                  (dir / "reference.csv").string() + " --out " + (dir / "ahrs").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("no log metadata"), std::string::npos) << r.output;  // meta.yaml was read
  EXPECT_NE(r.output.find("attitude RMSE"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace quadnav::testing
