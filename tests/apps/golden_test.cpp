// Golden outputs (tests/golden/README.md): a short default-scenario flight and its estimates with
// both filters and both engines of the full filter, as the command line writes them, compared with
// files committed in tests/golden/. A change that moves any result fails here until the golden
// files are regenerated on purpose (QUADNAV_UPDATE_GOLDEN=1), with the reason in the commit.
//
// The golden files keep every GOLDEN_STRIDE-th row (the first and the last always) with 12
// significant digits; a cell matches when both are empty or |got - golden| <= kAbs + kRel |golden|.
// kRel is 1e-9: far below any change a model, a tuning or a formula would make, and far above the
// last-bit differences between compilers (gcc Release, clang sanitizer build).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"
#include "quadnav/io/csv.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

constexpr double kRel = 1e-9;
constexpr double kAbs = 1e-12;
constexpr std::size_t kStride = 5;

const fs::path kGoldenDir = fs::path(QUADNAV_SOURCE_DIR) / "tests" / "golden";

bool updating() { return std::getenv("QUADNAV_UPDATE_GOLDEN") != nullptr; }

// The kept rows of a table: 0, kStride, 2 kStride, ..., and the last.
std::vector<std::size_t> kept_rows(std::size_t n) {
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < n; i += kStride) k.push_back(i);
  if (n > 0 && k.back() != n - 1) k.push_back(n - 1);
  return k;
}

std::string cell(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

void write_golden(const io::CsvTable& t, const fs::path& path) {
  std::ofstream out(path);
  for (std::size_t c = 0; c < t.columns.size(); ++c) out << (c ? "," : "") << t.columns[c];
  out << "\n";
  for (std::size_t r : kept_rows(t.rows.size())) {
    for (std::size_t c = 0; c < t.columns.size(); ++c) out << (c ? "," : "") << cell(t.rows[r][c]);
    out << "\n";
  }
}

// Cells of `got` (the full table) that differ from `want` (its golden cut) beyond the tolerance;
// `first` describes the first one.
std::size_t count_mismatches(const io::CsvTable& got, const io::CsvTable& want, std::string& first) {
  const std::vector<std::size_t> rows = kept_rows(got.rows.size());
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < rows.size() && k < want.rows.size(); ++k) {
    for (std::size_t c = 0; c < want.columns.size() && c < got.columns.size(); ++c) {
      const double g = got.rows[rows[k]][c], w = want.rows[k][c];
      const bool same = (std::isnan(g) && std::isnan(w)) ||
                        (!std::isnan(g) && !std::isnan(w) && std::abs(g - w) <= kAbs + kRel * std::abs(w));
      if (same) continue;
      if (mismatches++ == 0) {
        std::ostringstream s;
        s.precision(17);
        s << "row " << rows[k] << " (golden line " << want.row_lines[k] << "), column " << want.columns[c]
          << ": got " << g << ", golden " << w;
        first = s.str();
      }
    }
  }
  return mismatches;
}

// Compares a freshly written CSV with its golden file; on QUADNAV_UPDATE_GOLDEN writes the golden.
void check_against_golden(const fs::path& got_path, const std::string& golden_name) {
  SCOPED_TRACE(golden_name);
  const io::CsvTable got = io::read_csv(got_path.string());
  ASSERT_TRUE(got.skipped.empty()) << got_path << ": the command wrote rows that do not read back";
  const fs::path golden_path = kGoldenDir / golden_name;
  if (updating()) {
    write_golden(got, golden_path);
    std::printf("golden: wrote %s (%zu of %zu rows)\n", golden_path.c_str(), kept_rows(got.rows.size()).size(),
                got.rows.size());
    return;
  }
  ASSERT_TRUE(fs::exists(golden_path)) << golden_path << " is missing; run QUADNAV_UPDATE_GOLDEN=1 ctest -R Golden";
  const io::CsvTable want = io::read_csv(golden_path.string());
  ASSERT_EQ(got.columns, want.columns) << "the columns changed";
  ASSERT_EQ(kept_rows(got.rows.size()).size(), want.rows.size()) << "the row count changed: " << got.rows.size()
                                                                 << " rows now";
  std::string first;
  const std::size_t mismatches = count_mismatches(got, want, first);
  EXPECT_EQ(mismatches, 0u) << mismatches << " cells differ from " << golden_path << "; first: " << first
                            << ". If the change is on purpose, regenerate with QUADNAV_UPDATE_GOLDEN=1 ctest -R Golden "
                               "and give the reason in the commit";
}

class Golden : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("golden"));
    const std::string scenario = (kGoldenDir / "short-flight.yaml").string();
    const CliResult sim = run_quadnav("-q simulate " + scenario + " --out " + dir_->string());
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path estimate(const std::string& name, const std::string& args) {
    const fs::path out = *dir_ / name;
    const CliResult r = run_quadnav("-q estimate " + (*dir_ / "sensors.csv").string() + " --reference " +
                                    (*dir_ / "truth.csv").string() + " --profile thesis " + args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out / "estimate.csv";
  }
  static fs::path* dir_;
};
fs::path* Golden::dir_ = nullptr;

TEST_F(Golden, SensorsCsv) { check_against_golden(*dir_ / "sensors.csv", "sensors.csv"); }
TEST_F(Golden, TruthCsv) { check_against_golden(*dir_ / "truth.csv", "truth.csv"); }
TEST_F(Golden, AhrsEstimate) { check_against_golden(estimate("ahrs", "--filter ahrs"), "estimate-ahrs.csv"); }
TEST_F(Golden, FullEstimateEkf) { check_against_golden(estimate("full", "--filter full"), "estimate-full-ekf.csv"); }
TEST_F(Golden, FullEstimateUkf) {
  const std::string config = (kGoldenDir / "full-ukf.yaml").string();
  check_against_golden(estimate("full-ukf", "--filter full --config " + config), "estimate-full-ukf.csv");
}

// The comparison itself: a full table cut to its golden matches it; one kept cell moved by
// 10 kRel is caught (and named), a move of 0.1 kRel or a change in a dropped row is not.
TEST(GoldenCompare, CatchesAMoveBeyondTheTolerance) {
  const fs::path d = fresh_dir("golden_compare");
  io::CsvTable full;
  full.columns = {"t_s", "a", "b"};
  for (int i = 0; i < 23; ++i) {
    const double t = 0.01 * i;
    full.rows.push_back({t, std::sin(10.0 * t) * 1e3, i % 3 == 0 ? std::nan("") : 1e-6 * i});
  }
  write_golden(full, d / "cut.csv");
  const io::CsvTable want = io::read_csv((d / "cut.csv").string());
  ASSERT_EQ(want.rows.size(), kept_rows(full.rows.size()).size());
  std::string first;
  EXPECT_EQ(count_mismatches(full, want, first), 0u) << first;

  io::CsvTable moved = full;
  moved.rows[10][1] *= 1.0 + 10.0 * kRel;  // row 10 is kept (stride 5)
  EXPECT_EQ(count_mismatches(moved, want, first), 1u);
  EXPECT_NE(first.find("column a"), std::string::npos) << first;
  moved = full;
  moved.rows[10][1] *= 1.0 + 0.1 * kRel;
  EXPECT_EQ(count_mismatches(moved, want, first), 0u);
  moved = full;
  moved.rows[11][1] += 1.0;  // row 11 is not kept
  EXPECT_EQ(count_mismatches(moved, want, first), 0u);
  moved = full;
  moved.rows[22][2] = std::nan("");  // the last row is always kept; an empty cell that was not
  EXPECT_EQ(count_mismatches(moved, want, first), 1u);
}

}  // namespace
}  // namespace quadnav::testing
