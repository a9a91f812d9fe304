// The program's own files, installed beside it or in the trees it was built from (data_files.hpp).

#include "data_files.hpp"

#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "quadnav/io/error.hpp"

#ifndef QUADNAV_TOOLS_DIR
#error "QUADNAV_TOOLS_DIR must name the source tree's tools/ directory"
#endif
#ifndef QUADNAV_WEB_DIR
#error "QUADNAV_WEB_DIR must name the build tree's web/ directory (apps/quadnav/CMakeLists.txt)"
#endif
#ifndef QUADNAV_DATA_FROM_BIN
#error "QUADNAV_DATA_FROM_BIN must name PREFIX/share/quadnav relative to PREFIX/bin (apps/quadnav/CMakeLists.txt)"
#endif

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

// PREFIX/share/quadnav of an installed program (/proc/self/exe: the executable itself, whatever
// the PATH or the working directory that started it); nothing if the link cannot be read.
std::optional<fs::path> installed_data_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return std::nullopt;
  return (exe.parent_path() / QUADNAV_DATA_FROM_BIN).lexically_normal();
}

bool holds_all(const fs::path& dir, const std::vector<std::string>& files) {
  for (const std::string& f : files) {
    std::error_code ec;
    if (!fs::is_regular_file(dir / f, ec)) return false;
  }
  return true;
}

DataDir find_data_dir(const char* env_name, const char* kind, const fs::path& built, const char* built_how,
             const std::vector<std::string>& files) {
  DataDir d;
  std::vector<DataDir::Candidate> candidates;
  if (const char* env = std::getenv(env_name); env != nullptr && *env != '\0') {
    d.from_env = true;
    candidates.push_back({env, env_name});
  } else {
    if (const auto data = installed_data_dir()) candidates.push_back({*data / kind, "installed"});
    candidates.push_back({built, built_how});
  }
  for (const DataDir::Candidate& c : candidates) {
    d.tried.push_back(c);
    if (holds_all(c.dir, files)) {
      d.dir = c.dir;
      d.how = c.how;
      break;
    }
  }
  return d;
}

}  // namespace

std::string DataDir::tried_text() const {
  std::string s;
  for (const Candidate& c : tried) s += (s.empty() ? "" : ", ") + c.dir.string() + " (" + c.how + ")";
  return s;
}

const fs::path& DataDir::demand(const std::string& files) const {
  if (!dir.empty()) return dir;
  if (from_env) throw io::InputError(tried.front().dir.string(), 0, tried.front().how, files + " not found there");
  throw std::runtime_error(files + " not found: looked in " + tried_text());
}

DataDir find_tools_dir(const std::vector<std::string>& files) {
  return find_data_dir("QUADNAV_TOOLS_DIR", "tools", QUADNAV_TOOLS_DIR, "source tree", files);
}

DataDir find_web_dir(const std::vector<std::string>& files) {
  return find_data_dir("QUADNAV_WEB_DIR", "web", QUADNAV_WEB_DIR, "build tree", files);
}

}  // namespace quadnav::app
