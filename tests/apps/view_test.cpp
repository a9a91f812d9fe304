// `quadnav view DIR` from the outside (issue 17 item 4): one self-contained HTML page of a simulate
// or estimate directory, and bad input as one line with exit code 2. The page in a browser is
// tests/apps/view_browser_test.py (Release tree); these run in the sanitizer tree too.

#include <algorithm>
#include <filesystem>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// The run's data, the JSON of the <script id="quadnav-data"> element.
std::string page_data(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"quadnav-data\">";
  const std::size_t a = page.find(open);
  if (a == std::string::npos) return {};
  const std::size_t b = page.find("</script>", a);
  return page.substr(a + open.size(), b - a - open.size());
}

// The frames a page of this estimate.csv holds at `rate_hz`: one about every 1/rate_hz of its rows'
// time span (rows at the sensors' times, a frame the first row at least 1/rate_hz after the last
// frame), and the last row.
double expected_frames(const fs::path& estimate, double rate_hz) {
  const io::CsvTable t = io::read_csv(estimate.string());
  return (t.rows.back()[0] - t.rows.front()[0]) * rate_hz + 1.0;
}

int frames_of(const std::string& data) {
  std::smatch m;
  return std::regex_search(data, m, std::regex("\"n\":([0-9]+)")) ? std::stoi(m[1]) : -1;
}

bool one_line_error(const std::string& output) {
  return output.rfind("quadnav: error: ", 0) == 0 && std::count(output.begin(), output.end(), '\n') == 1;
}

class ViewCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fresh_dir("view");
    write_file(root_ / "s.yaml", kTwoSecondFlight);
    const std::string sim = (root_ / "sim").string();
    CliResult r = run_quadnav("-q simulate " + (root_ / "s.yaml").string() + " --out " + sim);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    for (const char* filter : {"full", "ahrs"}) {
      r = run_quadnav("-q estimate " + sim + "/sensors.csv --filter " + filter + " --out " + sim + "/" + filter);
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
  }
  static fs::path root_;
};
fs::path ViewCli::root_;

TEST_F(ViewCli, EstimateDirectoryGivesOneSelfContainedPage) {
  const fs::path out = root_ / "pages" / "full.html";
  const CliResult r = run_quadnav("view " + (root_ / "sim" / "full").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("view: " + out.string()), std::string::npos) << r.output;
  const std::string page = read_file(out);
  ASSERT_FALSE(page.empty());
  EXPECT_LT(page.size(), 2u << 20);
  // Everything inlined: three.js (its licence line), the viewer's script, the data; nothing fetched.
  EXPECT_NE(page.find("Three.js Authors"), std::string::npos);
  EXPECT_NE(page.find("<script type=\"text/plain\" id=\"three-module\">"), std::string::npos);
  EXPECT_EQ(page.find("@QUADNAV_VIEW_"), std::string::npos) << "a template marker is left";
  EXPECT_FALSE(std::regex_search(page, std::regex(R"re(<script[^>]*\ssrc=|<link\s|<img\s|@import|url\()re")))
      << "the page refers to another file";
  // Only the page is in the output directory (no temporary left).
  EXPECT_EQ(std::distance(fs::directory_iterator(root_ / "pages"), fs::directory_iterator()), 1);

  const std::string data = page_data(page);
  ASSERT_FALSE(data.empty());
  EXPECT_NE(data.find("\"vehicle\":\"estimate\""), std::string::npos);
  EXPECT_EQ(data.find("\"ghost\":null"), std::string::npos) << "the truth of DIR/.. is the ghost";
  EXPECT_EQ(data.find("\"errors\":null"), std::string::npos);
  EXPECT_NE(data.find("\"sigma_p\":["), std::string::npos);
  EXPECT_NE(data.find("axis-aligned"), std::string::npos) << "the page says how the ellipsoid is drawn";
  for (const char* ir : {"X1", "X2", "Y1", "Y2", "Z1", "Z2"}) {
    EXPECT_NE(data.find(std::string("\"name\":\"") + ir + "\""), std::string::npos) << ir;
  }
  EXPECT_NE(data.find("meta.yaml"), std::string::npos) << "the room comes from the log's metadata";
  // 25 frames a second of the log's time by default.
  EXPECT_NEAR(frames_of(data), expected_frames(root_ / "sim" / "full" / "estimate.csv", 25.0), 1.5);
}

TEST_F(ViewCli, SimulateDirectoryShowsTheTruthAndTheDefaultOutIsInIt) {
  const fs::path sim = root_ / "sim";
  const CliResult r = run_quadnav("-q view " + sim.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(r.output.empty()) << r.output;
  const std::string data = page_data(read_file(sim / "view.html"));
  EXPECT_NE(data.find("\"vehicle\":\"truth\""), std::string::npos);
  EXPECT_NE(data.find("\"ghost\":null"), std::string::npos);
  EXPECT_NE(data.find("\"errors\":null"), std::string::npos);
  fs::remove(sim / "view.html");
}

TEST_F(ViewCli, AttitudeOnlyEstimateIsDrawnAtTheTruthsPositionAndSaysSo) {
  const fs::path out = root_ / "ahrs.html";
  const CliResult r = run_quadnav("-q view " + (root_ / "sim" / "ahrs").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string data = page_data(read_file(out));
  EXPECT_NE(data.find("\"vehicle\":\"estimate (attitude only)\""), std::string::npos);
  EXPECT_NE(data.find("drawn at the truth's position"), std::string::npos);
  EXPECT_NE(data.find("\"sigma_p\":null"), std::string::npos);
  EXPECT_NE(data.find("\"att_deg\":["), std::string::npos);
}

TEST_F(ViewCli, FrameRateThinsTheFrames) {
  const fs::path out = root_ / "slow.html";
  const CliResult r =
      run_quadnav("-q view " + (root_ / "sim" / "full").string() + " --frame-rate 5 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(frames_of(page_data(read_file(out))), expected_frames(root_ / "sim" / "full" / "estimate.csv", 5.0), 1.5);
}

TEST_F(ViewCli, BadInputIsOneLineAndExitCode2) {
  const fs::path empty = root_ / "empty";
  fs::create_directories(empty);
  CliResult r = run_quadnav("view " + (root_ / "no-such-dir").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(one_line_error(r.output)) << r.output;
  EXPECT_NE(r.output.find("not a directory"), std::string::npos) << r.output;

  r = run_quadnav("view " + empty.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(one_line_error(r.output)) << r.output;
  EXPECT_NE(r.output.find("nothing to view"), std::string::npos) << r.output;

  r = run_quadnav("view " + (root_ / "sim" / "full").string() + " --reference " + (root_ / "nope.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(one_line_error(r.output)) << r.output;

  const fs::path broken = root_ / "broken";
  fs::create_directories(broken);
  write_file(broken / "estimate.csv", "time,x\n1,2\n");
  r = run_quadnav("view " + broken.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(one_line_error(r.output)) << r.output;
  EXPECT_NE(r.output.find("t_s"), std::string::npos) << r.output;

  r = run_quadnav("view " + (root_ / "sim").string() + " --frame-rate 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;

  // The web directory without three.js: what to do about it, exit 2.
  const fs::path web = root_ / "web";
  fs::create_directories(web);
  write_file(web / "viewer.html", "x");
  write_file(web / "viewer.js", "x");
  r = run_quadnav_env("QUADNAV_WEB_DIR=" + web.string(), "view " + (root_ / "sim").string() + " --out " +
                                                             (root_ / "never.html").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(one_line_error(r.output)) << r.output;
  EXPECT_NE(r.output.find("scripts/setup"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root_ / "never.html"));
}

}  // namespace
}  // namespace quadnav::testing
