#pragma once
// Where the program finds its own files: the scripts it runs (tools/report.py, plot_sweep.py) and
// the viewer's page (web/). In order: the directory an environment variable names, if it is set
// (then nothing else); PREFIX/share/quadnav/<kind>/ when the program runs as PREFIX/bin/quadnav
// (installed: cmake --install); the source or build tree it was built from (docs/architecture.md,
// "Build").

#include <filesystem>
#include <string>
#include <vector>

namespace quadnav::app {

struct DataDir {
  struct Candidate {
    std::filesystem::path dir;
    std::string how;  // "QUADNAV_TOOLS_DIR", "installed", "source tree", "build tree"
  };
  std::filesystem::path dir;     // empty if no candidate holds every file asked for
  std::string how;               // the found candidate's
  bool from_env{false};          // the environment variable was set (the only candidate then)
  std::vector<Candidate> tried;  // every candidate looked at, in order

  /// "A (how), B (how)": the candidates, for an error message.
  std::string tried_text() const;

  /// dir, if found. Otherwise throws, naming `files` (e.g. "report.py and atomic_file.py") and
  /// where it looked: io::InputError when the environment variable named the directory (the
  /// user's input, exit 2), else std::runtime_error (the installation or the build tree lacks its
  /// own files, exit 1).
  const std::filesystem::path& demand(const std::string& files) const;
};

/// The directory of tools/report.py and the other scripts that holds every one of `files`
/// (QUADNAV_TOOLS_DIR, PREFIX/share/quadnav/tools, the source tree's tools/).
DataDir find_tools_dir(const std::vector<std::string>& files);

/// The directory of the viewer's page that holds every one of `files` (QUADNAV_WEB_DIR,
/// PREFIX/share/quadnav/web, the build tree's web/).
DataDir find_web_dir(const std::vector<std::string>& files);

}  // namespace quadnav::app
