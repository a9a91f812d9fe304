// The onboard sources stay freestanding: no floating point, heap, exceptions, RTTI or C++
// library headers (the AVR toolchain has none), checked on the source text itself. The
// host-only helpers (host_*.hpp) are exempt. The navigation task - its filter (nav_filter.*),
// position control (position_control.*) and their schedule (navigator.*) - is the one float
// code: float, never double (double is float on the AVR and 64 bits on the host, so the two
// builds would compute different things); the 381-Hz slot's sources and nav_accumulator.hpp stay
// integer, and only the navigation task and the host model of the main loop that runs it
// (main_loop.*) include it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <cctype>
#include <string>

namespace {

std::string strip_comments(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "//") == 0) {
      while (i < s.size() && s[i] != '\n') ++i;
      out += '\n';
    } else if (s.compare(i, 2, "/*") == 0) {
      i = s.find("*/", i + 2);
      if (i == std::string::npos) break;
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

// Identifiers of the code (letters, digits, underscores), comments already removed.
std::set<std::string> identifiers(const std::string& code) {
  std::set<std::string> out;
  std::string cur;
  for (const char c : code) {
    if (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_') {
      cur += c;
    } else if (!cur.empty()) {
      out.insert(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.insert(cur);
  return out;
}

bool is_navigation_task(const std::string& name) {
  return name.rfind("nav_filter.", 0) == 0 || name.rfind("position_control.", 0) == 0 ||
         name.rfind("navigator.", 0) == 0;
}

TEST(OnboardLint, SourcesAreFreestandingIntegerCode) {
  const std::filesystem::path dir =
      std::filesystem::path(QUADNAV_SOURCE_DIR) / "src/quadnav/onboard";
  const std::set<std::string> forbidden = {
      "float", "double", "new", "delete", "malloc", "calloc", "realloc", "free", "throw",
      "try", "catch", "typeid", "dynamic_cast", "std"};
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if ((ext != ".hpp" && ext != ".cpp") || name.rfind("host_", 0) == 0) continue;
    const bool float_code = is_navigation_task(name);
    std::ifstream f(entry.path());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string code = strip_comments(ss.str());
    for (const std::string& id : identifiers(code)) {
      if (float_code && id == "float") continue;
      EXPECT_EQ(forbidden.count(id), 0u) << name << " uses '" << id << "'";
    }
    std::istringstream lines(code);
    for (std::string line; std::getline(lines, line);) {
      const auto pos = line.find("#include <");
      if (pos == std::string::npos) continue;
      const std::string h = line.substr(pos + 10, line.find('>', pos) - pos - 10);
      EXPECT_TRUE(h == "stdint.h" || h == "avr/pgmspace.h") << name << " includes <" << h << ">";
    }
    ++files;
  }
  EXPECT_GE(files, 10);
}

// The float code is only where it is allowed: nothing of the slot includes the navigation task.
TEST(OnboardLint, OnlyTheNavigationTaskUsesFloat) {
  const std::filesystem::path dir =
      std::filesystem::path(QUADNAV_SOURCE_DIR) / "src/quadnav/onboard";
  int float_files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("host_", 0) == 0) continue;
    std::ifstream f(entry.path());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string code = strip_comments(ss.str());
    if (identifiers(code).count("float") != 0) {
      ++float_files;
      EXPECT_TRUE(is_navigation_task(name)) << name << " uses float";
    }
    if (!is_navigation_task(name) && name.rfind("main_loop.", 0) != 0) {
      for (const char* h : {"nav_filter.hpp", "position_control.hpp", "navigator.hpp"}) {
        EXPECT_EQ(code.find(h), std::string::npos) << name << " includes the float " << h;
      }
    }
  }
  EXPECT_EQ(float_files, 6);  // nav_filter, position_control and navigator, .hpp and .cpp
}

}  // namespace
