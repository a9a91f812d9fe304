// Where the program finds its own files, and its version (issue 17 item 5; docs/architecture.md,
// "Install"). The installed tree is tests/apps/install_test.py (Release tree); these run the
// build tree's program, in the sanitizer tree too.

#include <algorithm>
#include <filesystem>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"

#ifndef QUADNAV_PROJECT_VERSION
#error "QUADNAV_PROJECT_VERSION must be the project's VERSION (tests/apps/CMakeLists.txt)"
#endif

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

// The program's own lookup, without a developer's overrides.
constexpr const char* kNoOverrides = "env -u QUADNAV_TOOLS_DIR -u QUADNAV_WEB_DIR";

TEST(ProgramFiles, VersionFlagPrintsTheProjectVersionAndTheCommit) {
  const CliResult r = run_quadnav("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The commit only when configured in a git checkout.
  const std::regex line("quadnav " + std::regex_replace(std::string(QUADNAV_PROJECT_VERSION), std::regex("\\."), "\\.") +
                        "( \\([0-9a-f]{4,40}\\))?\n");
  EXPECT_TRUE(std::regex_match(r.output, line)) << r.output;
  // `quadnav version` starts with the same line.
  const CliResult v = run_quadnav("version");
  EXPECT_EQ(v.exit_code, 0) << v.output;
  EXPECT_EQ(v.output.rfind(r.output, 0), 0U) << v.output;
}

TEST(ProgramFiles, BuildTreeProgramUsesTheSourceTreesScriptsAndTheBuildTreesPage) {
  const CliResult r = run_quadnav_env(kNoOverrides, "version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tools: " + (fs::path(QUADNAV_SOURCE_DIR) / "tools").string() + " (source tree)\n"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("web:   " + (fs::path(QUADNAV_BINARY_DIR) / "web").string() + " (build tree)"),
            std::string::npos)
      << r.output;
}

TEST(ProgramFiles, AnOverrideWithoutTheScriptIsBadInputNamingIt) {
  const fs::path d = fresh_dir("program_files");
  const fs::path empty = d / "tools";
  fs::create_directories(empty);
  fs::create_directories(d / "run");
  const std::string env = "QUADNAV_TOOLS_DIR=" + empty.string();
  CliResult r = run_quadnav_env(env, "report " + (d / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output.rfind("quadnav: error: ", 0), 0U) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find(empty.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("QUADNAV_TOOLS_DIR"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "run" / "report")) << r.output;
  // The override is the only place looked in: the source tree's tools/ is not used instead.
  r = run_quadnav_env(env, "version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tools: not found: looked in " + empty.string() + " (QUADNAV_TOOLS_DIR)\n"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace quadnav::testing
