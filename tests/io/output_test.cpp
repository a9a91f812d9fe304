// Atomic outputs (issue 7 item 5): a file is visible under its name only when complete, a file
// never committed leaves nothing, and the registry names what was completed.

#include "quadnav/io/output.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"

namespace quadnav::io {
namespace {

namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadnav_output_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

std::size_t entries(const fs::path& d) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}

TEST(AtomicOstream, StreamsIntoATemporaryAndRenamesOnCommit) {
  const fs::path d = fresh("stream");
  const fs::path p = d / "raw.csv";
  std::string expected;
  {
    AtomicOstream out(p.string());
    for (int i = 0; i < 20000; ++i) {  // more than any stream or stdio buffer
      out << i << ',' << std::setprecision(17) << i * 0.1 << '\n';
      std::ostringstream line;
      line << i << ',' << std::setprecision(17) << i * 0.1 << '\n';
      expected += line.str();
    }
    out.put('x');
    expected += 'x';
    EXPECT_FALSE(fs::exists(p)) << "visible before commit";
    EXPECT_EQ(entries(d), 1u);  // the temporary only
    out.commit();
  }
  EXPECT_EQ(read_text(p), expected);
  EXPECT_EQ(entries(d), 1u);  // no temporary left
  const auto done = completed_files();
  EXPECT_NE(std::find(done.begin(), done.end(), p.string()), done.end());
  fs::remove_all(d);
}

TEST(AtomicOstream, NotCommittedLeavesNothing) {
  const fs::path d = fresh("abandon");
  {
    AtomicOstream out((d / "errors.json").string());
    out << "{\n  \"half\": ";
  }
  EXPECT_EQ(entries(d), 0u);
  fs::remove_all(d);
}

TEST(AtomicOstream, UnwritableDirectoryThrowsNamingThePath) {
  const fs::path d = fresh("nodir");
  const std::string p = (d / "no_such_dir" / "raw.csv").string();
  try {
    AtomicOstream out(p);
    FAIL() << "opened " << p;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace quadnav::io
