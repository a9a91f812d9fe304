// Input files whole, with limits (docs/reliability.md, "Input limits"), and the two error kinds.

#include "quadnav/io/input_file.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"

namespace quadnav::io {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("quadnav_input_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

template <typename F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return {};
}

constexpr InputLimits kSmall{"test file", 100, 10, true};

TEST(InputFile, ReadsAFileWithinItsLimits) {
  const fs::path p = temp_file("ok", "a,b\n1,2\n");
  EXPECT_EQ(read_input_file(p.string(), kSmall), "a,b\n1,2\n");
  fs::remove(p);
}

TEST(InputFile, DirectoryMissingFileTooLargeBinaryAndLongLineAreNamed) {
  EXPECT_NE(input_error([] { read_input_file("/tmp", kSmall); }).find("/tmp: is a directory, not a file"),
            std::string::npos);
  EXPECT_NE(input_error([] { read_input_file("/nonexistent/x.csv", kSmall); }).find("cannot open the file"),
            std::string::npos);
  const fs::path big = temp_file("big", std::string(101, 'x'));
  EXPECT_NE(input_error([&] { read_input_file(big.string(), kSmall); }).find("larger than 100 bytes, the limit for a test file"),
            std::string::npos);
  const fs::path nul = temp_file("nul", std::string("a\nb\0c\n", 6));
  EXPECT_NE(input_error([&] { read_input_file(nul.string(), kSmall); }).find(":2: binary data (a NUL byte at byte 3)"),
            std::string::npos);
  const fs::path line = temp_file("line", "short\n" + std::string(11, 'y') + "\n");
  EXPECT_NE(input_error([&] { read_input_file(line.string(), kSmall); }).find(":2: line longer than 10 bytes"),
            std::string::npos);
  for (const auto& p : {big, nul, line}) fs::remove(p);
}

TEST(InputFile, AnEndlessDeviceStopsAtItsFirstByteOrAtTheSizeLimit) {
  // /dev/zero is not a regular file: its size is learned by reading, and the first NUL ends it.
  EXPECT_NE(input_error([] { read_input_file("/dev/zero", kCsvLimits); }).find("/dev/zero:1: binary data"),
            std::string::npos);
  // A binary limit (no NUL check) stops at the size.
  static constexpr InputLimits kBinary{"byte stream", 1000, 0, false};
  EXPECT_NE(input_error([] { read_input_file("/dev/zero", kBinary); }).find("larger than 1000 bytes"), std::string::npos);
}

TEST(InputFile, DescribesByteCounts) {
  EXPECT_EQ(describe_bytes(kCsvLimits.max_bytes), "1 GiB");
  EXPECT_EQ(describe_bytes(kYamlLimits.max_bytes), "1 MiB");
  EXPECT_EQ(describe_bytes(64 * 1024), "64 KiB");
  EXPECT_EQ(describe_bytes(1000), "1000 bytes");
}

TEST(ErrorKinds, DemandThrowsAnInternalErrorNamingTheCheck) {
  const int answer = 41;
  try {
    QUADNAV_DEMAND(answer == 42, "the answer is " + std::to_string(answer));
    FAIL() << "no InternalError thrown";
  } catch (const InputError&) {
    FAIL() << "an internal invariant is not an input error";
  } catch (const InternalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("the answer is 41"), std::string::npos) << what;
    EXPECT_NE(what.find("input_file_test.cpp:"), std::string::npos) << what;
    EXPECT_NE(what.find("answer == 42 failed"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(QUADNAV_DEMAND(answer == 41, "unused"));
}

}  // namespace
}  // namespace quadnav::io
