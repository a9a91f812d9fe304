#include "quadnav/io/csv.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"

namespace quadnav::io {
namespace {

TEST(Csv, ParsesEmptyCellsAsMissingAndSkipsBadRows) {
  const auto t = parse_csv("t_s,a,b\n0,1,\n0.1,x,2\n0.2,nan,1\n0.3,1\n0.4,2,3\n", "s.csv");
  ASSERT_EQ(t.columns.size(), 3u);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_TRUE(std::isnan(t.rows[0][2]));
  EXPECT_DOUBLE_EQ(t.rows[1][2], 3.0);
  EXPECT_EQ(t.row_lines[1], 6u);
  ASSERT_EQ(t.skipped.size(), 3u);
  EXPECT_EQ(t.skipped[0].line, 3u);
  EXPECT_EQ(t.skipped[1].line, 4u);
  EXPECT_EQ(t.skipped[2].line, 5u);
  EXPECT_EQ(*t.column("b"), 2u);
  EXPECT_FALSE(t.column("zz").has_value());
}

TEST(Csv, RejectsEmptyFileAndDuplicateColumns) {
  EXPECT_THROW(parse_csv("", "e.csv"), InputError);
  EXPECT_THROW(parse_csv("a,a\n1,2\n", "d.csv"), InputError);
}

TEST(Csv, WriterRoundTripsDoublesExactly) {
  const auto dir = std::filesystem::temp_directory_path() / "quadnav_csv_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "x.csv").string();
  const double values[] = {0.1, 1.0 / 3.0, -2.5e-300, 123456789.123456789};
  {
    CsvWriter w(path, {"a", "b", "c", "d"});
    w.row(values, 4);
    w.row({std::nullopt, 1.0, std::nullopt, 2.0});
    EXPECT_FALSE(std::filesystem::exists(path)) << "visible before commit";
    w.commit();
  }
  const auto t = read_csv(path);
  ASSERT_EQ(t.rows.size(), 2u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(t.rows[0][static_cast<std::size_t>(i)], values[i]);
  EXPECT_TRUE(std::isnan(t.rows[1][0]));
  std::filesystem::remove_all(dir);
}

TEST(Csv, UncommittedFileLeavesNothingBehind) {
  const auto dir = std::filesystem::temp_directory_path() / "quadnav_csv_test2";
  std::filesystem::create_directories(dir);
  { CsvWriter w((dir / "y.csv").string(), {"a"}); }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

TEST(Json, NestedObjectsAndNonFinite) {
  JsonObject inner;
  inner.add("x", 1.5).add("bad", std::nan(""));
  JsonObject o;
  o.add("name", "a\"b").add("n", 3).add("inner", inner).add("v", std::vector<double>{1, 2});
  const std::string s = o.str();
  EXPECT_NE(s.find("\"name\": \"a\\\"b\""), std::string::npos);
  EXPECT_NE(s.find("\"bad\": null"), std::string::npos);
  EXPECT_NE(s.find("\"v\": [1, 2]"), std::string::npos);
}

}  // namespace
}  // namespace quadnav::io
