// quadnav report DIR [--out OUTDIR] [--reference REF.csv] [--sensors SENSORS.csv] [--room X,Y,Z]
// Figures and report.md of a run directory, drawn by tools/report.py with Debian's matplotlib
// (run with /usr/bin/python3, not the python3 first on PATH: design "Dependencies"). The script
// is found in QUADNAV_TOOLS_DIR (environment) or the source tree's tools/ (compile definition).
// Its exit code is passed through: 0 ok, 2 bad input or matplotlib/numpy missing, 1 internal.

#include <unistd.h>  // access

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/error.hpp"

#ifndef QUADNAV_TOOLS_DIR
#error "QUADNAV_TOOLS_DIR must name the source tree's tools/ directory"
#endif

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPython = "/usr/bin/python3";

}  // namespace

void add_report(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string dir, out, reference, sensors, room;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "report", "PNG/PDF figures and report.md of a simulate, estimate, calibrate or decode directory");
  sub->add_option("dir", opt->dir, "Run directory")->required();
  sub->add_option("--out", opt->out, "Output directory (default: DIR/report)");
  sub->add_option("--reference", opt->reference,
                  "truth.csv or reference.csv the estimate is compared with (default: DIR/truth.csv, "
                  "DIR/reference.csv, DIR/../truth.csv)");
  sub->add_option("--sensors", opt->sensors,
                  "sensors.csv the estimate was run on, for the measurement figure (default: DIR/sensors.csv, "
                  "DIR/../sensors.csv)");
  sub->add_option("--room", opt->room, "Room size x,y,z [m] for the track figures (default 4,4,4, App. A-2)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      if (!fs::is_directory(opt->dir)) throw io::InputError(opt->dir, 0, "dir", "not a directory");
      const char* env = std::getenv("QUADNAV_TOOLS_DIR");
      const bool from_env = env != nullptr && *env != '\0';
      const fs::path script = fs::path(from_env ? env : QUADNAV_TOOLS_DIR) / "report.py";
      if (!fs::exists(script)) {
        const std::string msg = fmt::format("the report script {} is missing", script.string());
        if (from_env) throw io::InputError(script.string(), 0, "QUADNAV_TOOLS_DIR", "report.py not found there");
        throw std::runtime_error(msg);
      }
      if (::access(kPython, X_OK) != 0) {
        throw io::InputError(kPython, 0, "python3",
                             "not found: install Debian's python3, python3-matplotlib and python3-numpy");
      }
      const std::string out = opt->out.empty() ? (fs::path(opt->dir) / "report").string() : opt->out;
      // -B: running a report writes nothing into the source tree (no __pycache__ of atomic_file.py).
      std::vector<std::string> args = {kPython, "-B", script.string(), opt->dir, "--out", out};
      if (!opt->reference.empty()) {
        args.emplace_back("--reference");
        args.push_back(opt->reference);
      }
      if (!opt->sensors.empty()) {
        args.emplace_back("--sensors");
        args.push_back(opt->sensors);
      }
      if (!opt->room.empty()) {
        args.emplace_back("--room");
        args.push_back(opt->room);
      }
      if (global.quiet) args.emplace_back("--quiet");
      const int code = run_child(args);
      if (code < 0) throw std::runtime_error("the report script was killed");
      if (code == 0 && !global.quiet) fmt::print("report: {}\n", (fs::path(out) / "report.md").string());
      return code;
    };
  });
}

}  // namespace quadnav::app
