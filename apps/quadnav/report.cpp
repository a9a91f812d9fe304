// quadnav report DIR [--out OUTDIR] [--reference REF.csv] [--sensors SENSORS.csv] [--room X,Y,Z]
// Figures and report.md of a run directory, drawn by tools/report.py with Debian's matplotlib
// (run with /usr/bin/python3, not the python3 first on PATH: design "Dependencies"). The script
// is found in QUADNAV_TOOLS_DIR (environment), else installed beside the program
// (PREFIX/share/quadnav/tools), else in the source tree's tools/ (data_files.hpp).
// Its exit code is passed through: 0 ok, 2 bad input or matplotlib/numpy missing, 1 internal.

#include <unistd.h>  // access

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "data_files.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/records/metadata.hpp"

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPython = "/usr/bin/python3";

struct RoomChoice {
  std::string text;       // x,y,z for report.py
  std::string source;     // for report.md
  bool fallback{false};   // no metadata and no --room: report.py takes the estimate's own room
                          // (summary.json's setup.room_m) when it has one, else this default
};

// The room of the figures: the log's metadata (a simulate or calibrate directory's meta.yaml, or
// the metadata beside the sensors.csv an estimate ran on); --room must agree with it unless
// --override-metadata; without metadata --room, else the room the estimate ran with (report.py reads
// summary.json), else App. A-2's 4 x 4 x 4 m.
template <class Options>
RoomChoice report_room(const Options& opt) {
  const fs::path dir(opt.dir);
  std::optional<records::LogMetadata> meta;
  if (!opt.meta.empty()) {
    meta = records::read_metadata(opt.meta);
  } else if (fs::exists(dir / "meta.yaml")) {
    meta = records::read_metadata((dir / "meta.yaml").string());
  } else {
    std::optional<std::string> sensors = path_in_summary((dir / "summary.json").string(), "sensors");
    if (!opt.sensors.empty()) sensors = opt.sensors;
    if (sensors) meta = records::find_metadata(*sensors);
  }
  std::optional<std::array<double, 3>> given;
  if (!opt.room.empty()) {
    std::array<double, 3> v{};
    char c1 = 0, c2 = 0;
    std::istringstream in(opt.room);
    if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
        !(v[0] > 0 && v[1] > 0 && v[2] > 0 && std::isfinite(v[0] + v[1] + v[2]))) {
      throw io::InputError("", 0, "--room", "expected three positive sizes x,y,z in metres, got '" + opt.room + "'");
    }
    given = v;
  }
  const auto text = [](double x, double y, double z) {
    return io::format_double(x) + "," + io::format_double(y) + "," + io::format_double(z);
  };
  if (meta && meta->room) {
    const math::Room& r = *meta->room;
    if (given) {
      const bool same = std::abs((*given)[0] - r.x_room_m) < 1e-9 && std::abs((*given)[1] - r.y_room_m) < 1e-9 &&
                        std::abs((*given)[2] - r.z_room_m) < 1e-9;
      if (!same && !opt.override_metadata) {
        throw io::InputError("", 0, "--room",
                             opt.room + " contradicts the log's metadata " + meta->where("room.x_room_m") + ": " +
                                 text(r.x_room_m, r.y_room_m, r.z_room_m) +
                                 " m; leave --room out, or add --override-metadata to draw it anyway");
      }
      if (!same) return {opt.room, "--room, over the log's metadata " + meta->file + " (--override-metadata)"};
    }
    return {text(r.x_room_m, r.y_room_m, r.z_room_m), "the log's metadata " + meta->file};
  }
  if (given) return {opt.room, "--room"};
  return {"4,4,4",
          meta ? "the log's metadata " + meta->file + " has no room: the App. A-2 default"
               : "no log metadata found: the App. A-2 default",
          true};
}

}  // namespace

void add_report(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string dir, out, reference, sensors, room, meta;
    bool override_metadata{false}, no_pdf{false};
    int dpi{0};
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
  sub->add_option("--room", opt->room,
                  "Room size x,y,z [m] for the track figures (default: the log's metadata, else 4,4,4 of App. A-2)");
  sub->add_option("--meta", opt->meta, "The log's metadata (default: DIR/meta.yaml, or beside the estimate's sensors.csv)");
  sub->add_flag("--override-metadata", opt->override_metadata, "Draw --room even where it contradicts the metadata");
  sub->add_flag("--no-pdf", opt->no_pdf, "PNG figures only (no PDF beside each)");
  sub->add_option("--dpi", opt->dpi, "Pixels per inch of the figures (20 ... 600; default: tools/report.py's)")
      ->check(CLI::Range(20, 600));
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      if (!fs::is_directory(opt->dir)) throw io::InputError(opt->dir, 0, "dir", "not a directory");
      // report.py imports atomic_file.py from its own directory.
      const fs::path script =
          find_tools_dir({"report.py", "atomic_file.py"}).demand("the report script report.py and its atomic_file.py") /
          "report.py";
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
      const RoomChoice room = report_room(*opt);
      args.emplace_back("--room");
      args.push_back(room.text);
      // One argument "--room-source=...": a source that starts with "--" ("--room") is no option.
      args.push_back("--room-source=" + room.source);
      if (room.fallback) args.emplace_back("--room-fallback");
      if (opt->no_pdf) args.insert(args.end(), "--no-pdf");
      if (opt->dpi > 0) args.insert(args.end(), {"--dpi", fmt::format("{}", opt->dpi)});
      if (global.quiet) args.emplace_back("--quiet");
      const int code = run_child(args);
      if (code < 0) throw std::runtime_error("the report script was killed");
      if (code == 0 && !global.quiet) {
        fmt::print("report: {} (drawn by {})\n", (fs::path(out) / "report.md").string(), script.string());
      }
      return code;
    };
  });
}

}  // namespace quadnav::app
