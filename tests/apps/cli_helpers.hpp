#pragma once
// Runs the quadnav binary and captures its exit code and output (tests only).

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

namespace quadnav::testing {

/// A 2-s flight (a scenario: take-off hold, then one leg), short enough for every end-to-end test.
inline constexpr const char* kTwoSecondFlight =
    "duration_s: 2.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}\n"
    "    - {t_s: 2.0, x_m: 2.2, y_m: 1.9, z_m: -1.3}\n";

struct CliResult {
  int exit_code{-1};
  std::string output;  // stdout and stderr together
};

inline CliResult run_quadnav(const std::string& args) {
  const std::string cmd = std::string(QUADNAV_EXE) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Same, with environment assignments ("NAME=value ...", shell syntax) before the command.
inline CliResult run_quadnav_env(const std::string& env, const std::string& args) {
  const std::string cmd = env + " " + std::string(QUADNAV_EXE) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Directories fresh_dir made in this process; removed when it exits, unless a test failed (to
/// look at) or QUADNAV_KEEP_TEST_DIRS is set.
inline void remove_at_exit(const std::filesystem::path& d) {
  struct Registry {
    std::vector<std::filesystem::path> dirs;
    ~Registry() {
      if (std::getenv("QUADNAV_KEEP_TEST_DIRS") != nullptr || ::testing::UnitTest::GetInstance()->Failed()) return;
      std::error_code ec;
      for (const auto& p : dirs) std::filesystem::remove_all(p, ec);
    }
  };
  static Registry registry;
  registry.dirs.push_back(d);
}

/// A fresh, empty temporary directory for one test. The process id keeps test processes that ctest
/// runs in parallel (and two builds' suites run at once) out of each other's directories.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("quadnav_cli_" + name + "_" + std::to_string(static_cast<long>(::getpid())));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  remove_at_exit(d);
  return d;
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

/// The whole file as bytes ("" if it cannot be read).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace quadnav::testing
