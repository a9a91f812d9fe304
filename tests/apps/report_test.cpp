// `quadnav report` and `quadnav observe --trajectory` from the outside (issue 6, items 1, 3, 5):
// every expected figure as a valid PNG of the stated size and a PDF, report.md embedding them,
// exit code 2 for bad input and for a missing matplotlib; observability.csv's ranks equal those
// of `quadnav observe` flying the same scenario. Issue 14, item 3: report.md states the verdict
// (of an estimate, or of a simulate run's in-loop estimate) with its events, and the states and
// errors figures shade as many invalid intervals as estimate.csv's validity columns hold.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// A short flight that moves in all three axes, so that the states are generic.
const char* kShortFlight =
    "duration_s: 3.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n"
    "    - {t_s: 1.5, x_m: 2.0, y_m: 1.8, z_m: -1.3}\n"
    "    - {t_s: 3.0, x_m: 2.4, y_m: 2.3, z_m: -1.2}\n";

constexpr std::uint32_t kWidthPx = 1600;  // tools/report.py: 16 x 10 in at 100 dpi
constexpr std::uint32_t kHeightPx = 1000;

struct PngHeader {
  bool valid{false};
  std::uint32_t width{0}, height{0};
};

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

// PNG signature, then the first chunk must be IHDR of length 13 (PNG spec, 5.2 and 11.2.2).
PngHeader read_png_header(const fs::path& p) {
  const std::string s = read_file(p);
  PngHeader h;
  static const std::string kSig = std::string("\x89PNG\r\n\x1a\n", 8);
  if (s.size() < 8 + 8 + 13 || s.compare(0, 8, kSig) != 0) return h;
  if (be32(s, 8) != 13 || s.compare(12, 4, "IHDR") != 0) return h;
  h.width = be32(s, 16);
  h.height = be32(s, 20);
  const auto bit_depth = static_cast<unsigned char>(s[24]);
  h.valid = h.width > 0 && h.height > 0 && bit_depth == 8;
  return h;
}

// One simulated flight, its full-filter estimate and observability along it, shared by the tests.
class ReportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fresh_dir("report");
    write_file(root_ / "s.yaml", kShortFlight);
    const std::string sim = (root_ / "sim").string();
    CliResult r = run_quadnav("-q simulate " + (root_ / "s.yaml").string() + " --out " + sim);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = run_quadnav("-q estimate " + sim + "/sensors.csv --reference " + sim + "/truth.csv --filter full --out " +
                    sim + "/full");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = run_quadnav("observe --filter full --trajectory " + sim + "/truth.csv --out " + sim + "/full");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static fs::path root_;
};
fs::path ReportCli::root_;

void expect_figures(const fs::path& dir, const std::vector<std::string>& stems) {
  ASSERT_TRUE(fs::exists(dir / "report.md")) << dir;
  const std::string md = read_file(dir / "report.md");
  for (const auto& stem : stems) {
    const fs::path png = dir / (stem + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    const PngHeader h = read_png_header(png);
    EXPECT_TRUE(h.valid) << png;
    EXPECT_EQ(h.width, kWidthPx) << png;
    EXPECT_EQ(h.height, kHeightPx) << png;
    const fs::path pdf = dir / (stem + ".pdf");
    ASSERT_TRUE(fs::exists(pdf)) << pdf;
    EXPECT_EQ(read_file(pdf).substr(0, 5), "%PDF-") << pdf;
    EXPECT_NE(md.find("](" + stem + ".png)"), std::string::npos) << "report.md does not embed " << stem;
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".part-"), std::string::npos) << "temporary left: " << e.path();
  }
  // Its inputs named relative to the report (the run and its report move together).
  EXPECT_EQ(md.find("`/"), std::string::npos) << "an absolute path in report.md:\n" << md.substr(0, 600);
  EXPECT_NE(md.find("Inputs: `../"), std::string::npos) << md.substr(0, 600);
}

// The number of intervals in which estimate.csv's `column` is 0 (a run of invalid rows).
int invalid_intervals(const fs::path& estimate_csv, const std::string& column) {
  const io::CsvTable t = io::read_csv(estimate_csv.string());
  const std::optional<std::size_t> c = t.column(column);
  if (!c) return -1;
  int n = 0;
  bool before = false;
  for (const auto& row : t.rows) {
    const bool invalid = row[*c] == 0.0;
    n += invalid && !before ? 1 : 0;
    before = invalid;
  }
  return n;
}

// What report.md says under a figure: from its image to the next heading.
std::string under_figure(const std::string& md, const std::string& stem) {
  const std::size_t at = md.find("](" + stem + ".png)");
  if (at == std::string::npos) return "";
  return md.substr(at, md.find("\n#", at) - at);
}

// The states and errors figures shade as many invalid intervals per group as estimate.csv has.
void expect_shading_as_in(const std::string& md, const fs::path& estimate_csv) {
  const std::string line = "Shaded invalid intervals (grey): position " +
                           std::to_string(invalid_intervals(estimate_csv, "position_valid")) + ", velocity " +
                           std::to_string(invalid_intervals(estimate_csv, "velocity_valid")) + ", attitude " +
                           std::to_string(invalid_intervals(estimate_csv, "attitude_valid")) + ".";
  for (const char* stem : {"states", "errors"}) {
    EXPECT_NE(under_figure(md, stem).find(line), std::string::npos) << stem << ": " << line << "\n" << md;
  }
}

TEST_F(ReportCli, EstimateReportHasEveryFigureAsPngOfTheStatedSizeAndPdf) {
  const fs::path out = root_ / "rep";
  // The estimate directory sits inside the flight's: sensors.csv, truth.csv and commands.csv are
  // found in DIR/.. (the demo's layout).
  const CliResult r = run_quadnav("report " + (root_ / "sim" / "full").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find((out / "report.md").string()), std::string::npos) << r.output;
  expect_figures(out, {"states", "errors", "measurements", "reference", "consistency", "observability", "track3d",
                       "topview", "commands"});
  const std::string md = read_file(out / "report.md");
  // The tables name each number by its summary.json key, in that key's unit (issue 17, item 6):
  // the roll RMSE is rmse.phi_rad, in rad, the same number.
  const std::string summary = read_file(root_ / "sim" / "full" / "summary.json");
  const std::string rmse = summary.substr(std::min(summary.find("\"rmse\":"), summary.size()));
  std::smatch phi;
  ASSERT_TRUE(std::regex_search(rmse, phi, std::regex("\"phi_rad\":\\s*([-0-9.eE+]+)"))) << summary;
  std::array<char, 96> row{};
  std::snprintf(row.data(), row.size(), "| roll φ | `phi_rad` | %.4g | rad |", std::stod(phi[1]));
  EXPECT_NE(md.find(row.data()), std::string::npos) << row.data() << "\n" << md;
  // NEES and NIS over time against their bands (issue 17, item 7): the state's NEES and every
  // measurement kind's NIS, with the filter's own degrees of freedom.
  const std::string consistency = under_figure(md, "consistency");
  for (const char* panel : {"NEES (15 dof) ", "NIS mag (3 dof) ", "NIS ir_x1 (1 dof) ", "NIS ir_z2 (1 dof) "}) {
    EXPECT_NE(consistency.find(panel), std::string::npos) << panel << "\n" << consistency;
  }
  // The observability figure counts the rank-deficient points of observability.csv.
  const io::CsvTable obs = io::read_csv((root_ / "sim" / "full" / "observability.csv").string());
  int deficient = 0;
  for (const auto& point : obs.rows) deficient += point[1] < 15 ? 1 : 0;
  EXPECT_NE(under_figure(md, "observability")
                .find("Rank below 15 at " + std::to_string(deficient) + " of " + std::to_string(obs.rows.size()) + " points."),
            std::string::npos)
      << md;
  // The section against the reference (errors.csv, estimate.csv's statuses): the consistency of
  // attitude and position, and every kind's samples by what became of them.
  EXPECT_NE(md.find("## Against the reference"), std::string::npos) << md;
  EXPECT_NE(md.find("| attitude | "), std::string::npos) << md;
  EXPECT_NE(md.find("| position | "), std::string::npos) << md;
  EXPECT_NE(md.find("| ir_x1 | "), std::string::npos) << md;
  // The summary table carries the RMSE and NIS of summary.json.
  EXPECT_NE(md.find("| roll φ |"), std::string::npos);
  EXPECT_NE(md.find("| ir_z1 |"), std::string::npos);
  EXPECT_NE(md.find("truth.csv"), std::string::npos) << "the reference is not named";
  // The verdict, before the summary tables; nothing invalid, nothing shaded.
  EXPECT_LT(md.find("**Verdict: ok** (robust profile)."), md.find("## Estimate")) << md;
  expect_shading_as_in(md, root_ / "sim" / "full" / "estimate.csv");
  EXPECT_NE(md.find("Shaded invalid intervals (grey): position 0, velocity 0, attitude 0."), std::string::npos);
}

// X1 and Z1 only: y is never measured, position and velocity are invalid from the first row
// (docs/reliability.md, "Validity and the verdict"), the verdict is invalid.
TEST_F(ReportCli, InvalidEstimateStatesItsVerdictEventsAndShadedIntervals) {
  const std::string sim = (root_ / "sim").string();
  const fs::path est = root_ / "sim" / "x1z1";
  CliResult r = run_quadnav("-q estimate " + sim + "/sensors.csv --reference " + sim + "/truth.csv --ir X1,Z1 --out " +
                            est.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("-q report " + est.string() + " --no-pdf --out " + (root_ / "rep_x1z1").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = read_file(root_ / "rep_x1z1" / "report.md");
  const std::size_t verdict = md.find("## Verdict of the estimate: invalid\n");
  ASSERT_NE(verdict, std::string::npos) << md;
  EXPECT_LT(verdict, md.find("## Estimate")) << "the verdict comes before the summary tables";
  EXPECT_NE(md.find("**Verdict: invalid** (robust profile). The estimate cannot be trusted"), std::string::npos) << md;
  EXPECT_NE(md.find("grey spans mark where a state group"), std::string::npos) << "what it means for the figures";
  EXPECT_NE(md.find("- position invalid at the end of the run\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| t [s] | what | why |\n"), std::string::npos) << md;
  EXPECT_NE(md.find(" | position_invalid | no accepted IR range on y since the start |\n"), std::string::npos) << md;
  EXPECT_NE(md.find(" | velocity_invalid | no accepted IR range on y since the start |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("- position invalid for "), std::string::npos) << md;
  EXPECT_NE(md.find("- attitude valid at every row"), std::string::npos) << md;
  ASSERT_EQ(invalid_intervals(est / "estimate.csv", "position_valid"), 1);
  expect_shading_as_in(md, est / "estimate.csv");
}

// All six IR dead for 3 s of an 8-s flight flown on the estimate: simulate's summary.json carries
// the in-loop estimate's verdict, degraded, with position invalid and valid again.
TEST_F(ReportCli, SimulateRunFlownOnTheEstimateShowsTheInLoopVerdict) {
  std::string scenario =
      "duration_s: 8.0\n"
      "trajectory:\n"
      "  waypoints:\n"
      "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n"
      "    - {t_s: 4.0, x_m: 2.0, y_m: 1.8, z_m: -1.3}\n"
      "    - {t_s: 8.0, x_m: 2.4, y_m: 2.3, z_m: -1.2}\n"
      "faults:\n";
  for (const char* ir : {"X1", "X2", "Y1", "Y2", "Z1", "Z2"}) {
    scenario += std::string("  - {type: ir_dead, sensor: ") + ir + ", start_s: 2.0, duration_s: 3.0}\n";
  }
  const fs::path d = root_ / "dropout";
  fs::create_directories(d);
  write_file(d / "s.yaml", scenario);
  CliResult r = run_quadnav("-q simulate " + (d / "s.yaml").string() + " --fly-on estimate --out " + (d / "fly").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("-q report " + (d / "fly").string() + " --no-pdf --out " + (d / "rep").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = read_file(d / "rep" / "report.md");
  EXPECT_LT(md.find("## Verdict of the in-loop estimate: degraded\n"), md.find("## Simulation")) << md;
  EXPECT_NE(md.find("**Verdict: degraded** (robust profile)."), std::string::npos) << md;
  EXPECT_NE(md.find(" | position_invalid | sigma "), std::string::npos) << md;
  EXPECT_NE(md.find(" | position_valid | - |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| `fly_on` | estimate | - |"), std::string::npos) << md;
  ASSERT_GE(invalid_intervals(d / "fly" / "estimate.csv", "position_valid"), 1);
  expect_shading_as_in(md, d / "fly" / "estimate.csv");
}

// A log without metadata is drawn in the room its estimate ran with (summary.json's setup.room_m,
// e.g. the BROAD trials' 5 x 5 x 3 m), not in App. A-2's default (issue 17, item 7: "the real room").
TEST_F(ReportCli, EstimateWithoutMetadataIsDrawnInTheRoomItRanWith) {
  const fs::path d = fresh_dir("report_room");
  fs::copy_file(root_ / "sim" / "full" / "estimate.csv", d / "estimate.csv");
  write_file(d / "summary.json", "{\"filter\": \"full\", \"setup\": {\"room_m\": [5, 5, 3]}}\n");
  CliResult r = run_quadnav("-q report " + d.string() + " --no-pdf --out " + (d / "rep").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string md = read_file(d / "rep" / "report.md");
  EXPECT_NE(md.find("Room 5 × 5 × 3 m (the room the estimate ran with, summary.json's setup.room_m; "), std::string::npos)
      << md;
  r = run_quadnav("-q report " + d.string() + " --no-pdf --room 6,6,3 --out " + (d / "rep2").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  md = read_file(d / "rep2" / "report.md");
  EXPECT_NE(md.find("Room 6 × 6 × 3 m (--room)."), std::string::npos) << "--room still decides\n" << md;
}

// An estimate written before issue 14: no validity columns, no verdict. It still reports, and says so.
TEST_F(ReportCli, OlderEstimateWithoutVerdictOrValidityColumnsStillReports) {
  const fs::path old = root_ / "sim" / "old";  // in the flight's directory: truth.csv etc. in DIR/..
  fs::create_directories(old);
  std::istringstream in(read_file(root_ / "sim" / "full" / "estimate.csv"));
  std::ostringstream out;
  std::vector<bool> keep;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    if (keep.empty()) {
      for (const auto& c : cells) keep.push_back(c.size() < 6 || c.compare(c.size() - 6, 6, "_valid") != 0);
    }
    std::string kept;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (keep[i]) kept += (kept.empty() ? "" : ",") + cells[i];
    }
    out << kept << "\n";
  }
  write_file(old / "estimate.csv", out.str());
  ASSERT_EQ(invalid_intervals(old / "estimate.csv", "position_valid"), -1) << "a column was left";
  write_file(old / "summary.json", "{\"filter\": \"full\"}\n");
  const CliResult r = run_quadnav("-q report " + old.string() + " --no-pdf --out " + (root_ / "rep_old").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = read_file(root_ / "rep_old" / "report.md");
  EXPECT_NE(md.find("## Verdict of the estimate: no verdict recorded\n"), std::string::npos) << md;
  EXPECT_NE(md.find("estimate.csv has no validity columns either"), std::string::npos) << md;
  EXPECT_EQ(md.find("Shaded invalid intervals"), std::string::npos) << md;
  EXPECT_NE(under_figure(md, "errors").find("no validity columns"), std::string::npos) << md;
}

// Processes whose command line mentions `needle` (the python child names the output directory).
int processes_mentioning(const std::string& needle) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = read_file(e.path() / "cmdline");
    for (char& c : cmd) c = c == '\0' ? ' ' : c;
    if (cmd.find(needle) != std::string::npos) ++n;
  }
  return n;
}

// SIGTERM to quadnav while tools/report.py draws: the child gets it too and is waited for, so no
// python process and no temporary survive, and quadnav dies of the signal.
TEST_F(ReportCli, SigtermDuringReportStopsThePythonChildAndLeavesNoTemporary) {
  const fs::path out = root_ / "report_sigterm";
  fs::remove_all(out);
  const std::string dir = (root_ / "sim" / "full").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, STDOUT_FILENO);
    ::dup2(devnull, STDERR_FILENO);
    ::execl(QUADNAV_EXE, QUADNAV_EXE, "report", dir.c_str(), "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the python child has completed its first figure (a final name, not a temporary):
  // it is then inside its run, with its signal handlers installed, and has more figures to draw.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  auto started = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec)) {
      const std::string name = e.path().filename().string();
      if (name.front() != '.' && name.size() > 4 && name.compare(name.size() - 4, 4, ".png") == 0) return true;
    }
    return false;
  };
  while (!started() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(started()) << "report never started writing";
  ASSERT_EQ(processes_mentioning(out.string()), 2) << "quadnav and its python child";
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::string listing;
  for (const auto& e : fs::directory_iterator(out)) listing += " " + e.path().filename().string();
  SCOPED_TRACE("output directory after the signal:" + listing);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM)
      << "status " << status << (WIFEXITED(status) ? " exited " + std::to_string(WEXITSTATUS(status)) : "");
  EXPECT_EQ(processes_mentioning(out.string()), 0) << "a child outlived quadnav";
  EXPECT_FALSE(fs::exists(out / "report.md"));  // the last file written: the run was cut short
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().find(".part-"), std::string::npos) << "temporary left: " << e.path();
  }
}

TEST_F(ReportCli, SimulateDirectoryReportHasTrackCommandsAndSensors) {
  const fs::path out = root_ / "simrep";
  const CliResult r = run_quadnav("-q report " + (root_ / "sim").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "") << "--quiet prints nothing";
  expect_figures(out, {"states", "track3d", "topview", "commands", "sensors"});
  EXPECT_FALSE(fs::exists(out / "errors.png")) << "no estimate: no error figure";
  EXPECT_NE(read_file(out / "report.md").find("## Simulation"), std::string::npos);
  EXPECT_EQ(read_file(out / "report.md").find("Verdict"), std::string::npos) << "flown on the truth: no estimate to judge";
}

TEST_F(ReportCli, RawLogReportShowsRawAndCalibratedSignals) {
  // decode + calibrate of the simulated downlink: C-1 (raw counts) and C-2 (calibrated SI).
  const fs::path d = root_ / "raw";
  fs::create_directories(d);
  write_file(d / "s.yaml", std::string(kShortFlight) + "telemetry:\n  raw_bin: true\n");
  write_file(d / "calib.yaml", "static_segment:\n  mode: none\n");
  CliResult r = run_quadnav("-q simulate " + (d / "s.yaml").string() + " --out " + (d / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("-q decode " + (d / "run" / "raw.bin").string() + " --out " + (d / "dec").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("-q calibrate " + (d / "dec" / "raw.csv").string() + " --calib " + (d / "calib.yaml").string() +
                  " --out " + (d / "cal").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_quadnav("-q report " + (d / "cal").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_figures(d / "cal" / "report", {"raw", "calibrated"});
}

TEST_F(ReportCli, MissingOrEmptyDirectoryIsBadInputWithOneLine) {
  const fs::path d = fresh_dir("report_bad");
  CliResult r = run_quadnav("report " + (d / "nope").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nope"), std::string::npos) << r.output;
  fs::create_directories(d / "empty");
  r = run_quadnav("report " + (d / "empty").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nothing to report"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "empty" / "report" / "report.md"));
}

TEST_F(ReportCli, MissingMatplotlibGivesExitCode2AndAMessageNotATrace) {
  // A matplotlib package earlier on the path that fails to import as a missing one would.
  const fs::path d = fresh_dir("report_nompl");
  fs::create_directories(d / "shadow" / "matplotlib");
  write_file(d / "shadow" / "matplotlib" / "__init__.py",
             "raise ModuleNotFoundError(\"No module named 'matplotlib'\", name='matplotlib')\n");
  const CliResult r = run_quadnav_env("PYTHONPATH=" + (d / "shadow").string(),
                                      "report " + (root_ / "sim").string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("matplotlib"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
}

TEST_F(ReportCli, ObservabilityCsvRanksEqualObserveFlyingTheSameScenario) {
  // observe --trajectory linearises at the truth.csv rows (specific force from differentiated
  // velocity); observe --scenario at the simulator's own states and exact specific force.
  const std::string sim = (root_ / "sim").string();
  const fs::path d = root_ / "obs";
  for (const char* ir : {"X1,Y1,Z1", "X1,X2,Y1,Y2,Z1,Z2", "Z1"}) {
    SCOPED_TRACE(ir);
    CliResult r = run_quadnav(std::string("observe --filter full --ir ") + ir + " --trajectory " + sim +
                              "/truth.csv --out " + (d / "traj").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = run_quadnav(std::string("observe --filter full --ir ") + ir + " --every 0.1 --scenario " +
                    (root_ / "s.yaml").string() + " --out " + (d / "fly").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto traj = io::read_csv((d / "traj" / "observability.csv").string());
    const auto fly = io::read_csv((d / "fly" / "observability.csv").string());
    ASSERT_TRUE(traj.column("t_s") && traj.column("rank") && traj.column("condition") && traj.column("states"));
    // Default every-n: about 10 Hz on the 100 Hz truth.
    ASSERT_GE(traj.rows.size(), 2u);
    EXPECT_NEAR(traj.rows[1][0] - traj.rows[0][0], 0.1, 1e-9);
    std::map<long long, std::vector<double>> fly_at;
    for (const auto& row : fly.rows) fly_at[std::llround(row[0] * 1e3)] = row;
    int matched = 0;
    for (const auto& row : traj.rows) {
      const auto it = fly_at.find(std::llround(row[0] * 1e3));
      if (it == fly_at.end()) continue;
      ++matched;
      EXPECT_EQ(static_cast<int>(row[1]), static_cast<int>(it->second[1])) << "t = " << row[0];
      EXPECT_EQ(static_cast<int>(row[2]), 15);
      // Where W has full rank its condition number is meaningful: the same to a few per cent
      // (the differentiated specific force is close to the exact one). Rank-deficient W has
      // sigma_min at round-off, whose ratio means nothing.
      if (static_cast<int>(row[1]) == 15) {
        EXPECT_NEAR(std::log10(row[3]), std::log10(it->second[3]), 1e-6) << "t = " << row[0];
      }
    }
    EXPECT_GE(matched, 25);
    // The unobservable direction named by state (issue 17, item 7): a column per state of the full
    // filter, set exactly where W lacks rank; with Z1 alone x and y are never observed.
    const auto x = traj.column("unobservable_x_m");
    const auto y = traj.column("unobservable_y_m");
    ASSERT_TRUE(x && y && traj.column("unobservable_gyro_bias_z_rad_s"));
    for (const auto& row : traj.rows) {
      bool named = false;
      for (std::size_t c = 4; c < row.size(); ++c) named = named || !std::isnan(row[c]);
      EXPECT_EQ(named, row[1] < 15) << "t = " << row[0];
      if (std::string(ir) == "Z1") {
        EXPECT_FALSE(std::isnan(row[*x]) || std::isnan(row[*y])) << "t = " << row[0];
      }
    }
  }
}

TEST_F(ReportCli, ObserveTrajectoryRejectsBadInput) {
  const fs::path d = fresh_dir("observe_bad");
  write_file(d / "t.csv", "t_s,x_m\n0,1\n0.01,1\n0.02,1\n");
  CliResult r = run_quadnav("observe --trajectory " + (d / "t.csv").string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("y_m"), std::string::npos) << r.output;
  r = run_quadnav("observe --trajectory " + (d / "missing.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_quadnav("observe --filter ahrs --trajectory " + (root_ / "sim" / "truth.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
}  // namespace quadnav::testing
