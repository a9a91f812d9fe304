// The seed corpus of fuzz/fuzz_ulog.cpp is the tests' hand-built logs (ulog_seeds.hpp), byte for
// byte: a change of the builders shows here, and QUADNAV_WRITE_FUZZ_CORPUS=1 writes them anew.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/ulog/px4_import.hpp"
#include "quadnav/ulog/reader.hpp"
#include "ulog_seeds.hpp"

namespace quadnav::ulog {
namespace {

namespace fs = std::filesystem;

TEST(UlogFuzzCorpus, SeedsAreTheTestsHandBuiltLogs) {
  const fs::path dir = fs::path(QUADNAV_SOURCE_DIR) / "fuzz" / "corpus" / "fuzz_ulog";
  const bool write = std::getenv("QUADNAV_WRITE_FUZZ_CORPUS") != nullptr;
  for (const auto& [name, bytes] : testing::fuzz_seeds()) {
    if (write) {
      fs::create_directories(dir);
      std::ofstream(dir / name, std::ios::binary) << bytes;
    }
    std::ifstream in(dir / name, std::ios::binary);
    std::ostringstream committed;
    committed << in.rdbuf();
    EXPECT_EQ(committed.str(), bytes) << (dir / name) << " differs from ulog_seeds.hpp; rewrite the corpus with "
                                      << "QUADNAV_WRITE_FUZZ_CORPUS=1 ctest -R UlogFuzzCorpus";
    EXPECT_LE(bytes.size(), 4096u) << name;
    EXPECT_NO_THROW(parse(bytes, name)) << name;  // every seed is a valid log
  }
  // The PX4-like seed reaches the import (and the fuzzer with it).
  EXPECT_FALSE(import_px4(parse(testing::px4_like().str(), "px4_like.ulg")).sensors.empty());
}

}  // namespace
}  // namespace quadnav::ulog
