// quadnav --version: "quadnav 0.1.0 (608fa23)", the project's VERSION and the commit it was built
// from. quadnav version: the same line, then where the program finds its own files (the scripts
// of `report` and `sweep`, the page of `view`): installed beside it, or the trees it was built from.

#include <filesystem>
#include <string>

#include <fmt/core.h>

#include "build_info.hpp"
#include "commands.hpp"
#include "data_files.hpp"

namespace quadnav::app {
namespace {

std::string where(const DataDir& d) {
  if (d.dir.empty()) return "not found: looked in " + d.tried_text();
  return d.dir.string() + " (" + d.how + ")";
}

}  // namespace

void add_version(CLI::App& app, Command& run) {
  app.set_version_flag("--version", std::string("quadnav ") + build_version(), "Print the version and exit");
  CLI::App* sub =
      app.add_subcommand("version", "The version, the commit it was built from, and where its own files are found");
  sub->callback([&run] {
    run = [] {
      fmt::print("quadnav {}\n", build_version());
      fmt::print("tools: {}\n", where(find_tools_dir({"report.py", "plot_sweep.py", "atomic_file.py"})));
      const DataDir web = find_web_dir({"viewer.html", "viewer.js"});
      const bool three = !web.dir.empty() && std::filesystem::is_regular_file(web.dir / "three.module.min.js");
      fmt::print("web:   {}{}\n", where(web), web.dir.empty() || three ? "" : ", without three.module.min.js (npm)");
      return 0;
    };
  });
}

}  // namespace quadnav::app
