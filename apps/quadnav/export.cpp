// quadnav export DIR --tum [--reference REF.csv] [--out OUTDIR]
// Trajectories for the tools users already have: the TUM format `t x y z qx qy qz qw` that evo
// reads (space separated, '#' comment lines, Hamilton quaternion with the scalar last). The
// quaternion is that of R_ned_body (body FRD to the NED room frame, docs/conventions.md); the
// position is the NED room position. An AHRS estimate has no position: it is written as 0.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

struct TumStats {
  std::size_t rows{0};
  bool has_position{false};
};

// Seconds of an integer microsecond time, exactly: "<s>.<us, 6 digits>" (evo and the TUM tools
// read the timestamp as a decimal; a double's shortest text of t_us / 1e6 would not be exact).
std::string exact_seconds(std::uint64_t time_us) {
  return fmt::format("{}.{:06d}", time_us / 1'000'000, time_us % 1'000'000);
}

// One TUM file from a CSV with t_s, optionally x_m/y_m/z_m, and qw..qz or phi/theta/psi_rad (read
// as a reference: records::read_reference_log). Rows without a complete pose are skipped (and
// counted in the header).
TumStats write_tum(const std::string& csv_path, const std::string& tum_path, const std::string& what,
                   const std::optional<records::LogMetadata>& meta) {
  const io::CsvTable table = io::read_csv(csv_path);
  if (!table.column("qw") && !table.column("phi_rad")) {
    throw io::InputError(csv_path, 1, "phi_rad", "no attitude columns (phi_rad, theta_rad, psi_rad or qw, qx, qy, qz)");
  }
  const records::ReferenceLog log = records::read_reference_log(csv_path);
  TumStats st;
  st.has_position = std::any_of(log.rows.begin(), log.rows.end(),
                                [](const records::ReferenceRow& r) { return r.position_ned_m.has_value(); });
  std::string body;
  std::size_t skipped = log.skipped.size();
  for (const records::ReferenceRow& r : log.rows) {
    if (!r.q_ned_body || (st.has_position && !r.position_ned_m)) {
      ++skipped;
      continue;
    }
    const Eigen::Quaterniond& q = *r.q_ned_body;
    const Eigen::Vector3d p = r.position_ned_m.value_or(Eigen::Vector3d::Zero());
    body += fmt::format("{} {} {} {} {} {} {} {}\n", exact_seconds(r.time_us), io::format_double(p.x()),
                        io::format_double(p.y()), io::format_double(p.z()), io::format_double(q.x()),
                        io::format_double(q.y()), io::format_double(q.z()), io::format_double(q.w()));
    ++st.rows;
  }
  std::string head;
  head += fmt::format("# {} from {} (quadnav export --tum)\n", what, csv_path);
  head += "# t x y z qx qy qz qw: t [s]; position of the CoG in the NED room frame [m]";
  head += st.has_position ? "\n" : " (none in the source: written as 0)\n";
  head += "# quaternion of R_ned_body (body FRD -> NED), Hamilton, scalar last\n";
  if (meta && meta->room) {
    const math::Room& room = *meta->room;
    head += fmt::format("# room {} x {} x {} m, heading of its x axis {} deg (the log's metadata {})\n",
                        io::format_double(room.x_room_m), io::format_double(room.y_room_m),
                        io::format_double(room.z_room_m), io::format_double(math::rad_to_deg(room.psi_room_rad)),
                        meta->file);
  } else if (!meta) {
    head += "# no log metadata found: the room frame of the log is not known here\n";
  }
  if (skipped > 0) head += fmt::format("# {} rows without a complete pose skipped\n", skipped);
  io::AtomicFile out(tum_path);
  out.write(head);
  out.write(body);
  out.commit();
  return st;
}

}  // namespace

void add_export(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string dir, out, reference;
    bool tum{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("export", "Write a run's trajectories for other tools (TUM for evo)");
  sub->add_option("dir", opt->dir, "Directory of `estimate` (estimate.csv) and/or `simulate` (truth.csv)")->required();
  sub->add_flag("--tum", opt->tum, "TUM trajectories: estimate.tum and truth.tum (t x y z qx qy qz qw)");
  sub->add_option("--reference", opt->reference,
                  "truth.csv or reference.csv for truth.tum (default: DIR/truth.csv, DIR/reference.csv, or "
                  "the reference summary.json names)");
  sub->add_option("--out", opt->out, "Output directory (default: DIR)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      if (!opt->tum) throw io::InputError("", 0, "--tum", "choose a format (only --tum exists)");
      const fs::path dir(opt->dir);
      if (!fs::is_directory(dir)) throw io::InputError(opt->dir, 0, "dir", "not a directory");
      const fs::path estimate = dir / "estimate.csv";
      std::string reference = opt->reference;
      if (reference.empty()) {
        for (const char* name : {"truth.csv", "reference.csv"}) {
          if (fs::exists(dir / name)) {
            reference = (dir / name).string();
            break;
          }
        }
      }
      if (reference.empty()) {
        if (const auto r = path_in_summary((dir / "summary.json").string(), "reference")) reference = *r;
      }
      if (!reference.empty() && !fs::exists(reference)) {
        throw io::InputError(reference, 0, "--reference", "file not found");
      }
      const bool has_estimate = fs::exists(estimate);
      if (!has_estimate && reference.empty()) {
        throw io::InputError(opt->dir, 0, "dir", "nothing to export: no estimate.csv, truth.csv or reference.csv");
      }
      // The log's metadata: DIR/meta.yaml (simulate), else beside the sensors the estimate ran on.
      std::optional<records::LogMetadata> meta;
      if (fs::exists(dir / "meta.yaml")) {
        meta = records::read_metadata((dir / "meta.yaml").string());
      } else if (const auto sensors = path_in_summary((dir / "summary.json").string(), "sensors")) {
        meta = records::find_metadata(*sensors);
      }
      if (!meta && !reference.empty()) meta = records::find_metadata(reference);
      const std::string out = opt->out.empty() ? opt->dir : opt->out;
      make_output_dir(out);
      if (has_estimate) {
        const TumStats st = write_tum(estimate.string(), out + "/estimate.tum", "estimate", meta);
        if (!global.quiet) {
          fmt::print("wrote {}/estimate.tum ({} poses{})\n", out, st.rows,
                     st.has_position ? "" : ", attitude only: position 0");
        }
      }
      if (!reference.empty()) {
        const TumStats st = write_tum(reference, out + "/truth.tum", "truth/reference", meta);
        if (!global.quiet) {
          fmt::print("wrote {}/truth.tum ({} poses{}) from {}\n", out, st.rows,
                     st.has_position ? "" : ", attitude only: position 0", reference);
        }
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
