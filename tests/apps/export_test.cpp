// `quadnav export DIR --tum` from the outside (issue 6, item 4): the TUM files read back to the
// positions and attitudes of estimate.csv and truth.csv; bad input is exit code 2.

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

}  // namespace
}  // namespace quadnav::testing
