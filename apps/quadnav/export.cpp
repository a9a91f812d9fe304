// quadnav export DIR --tum [--reference REF.csv] [--out OUTDIR]
// Trajectories for the tools users already have: the TUM format `t x y z qx qy qz qw` that evo
// reads (space separated, '#' comment lines, Hamilton quaternion with the scalar last). The
// quaternion is that of R_ned_body (body FRD to the NED room frame, docs/conventions.md); the
// position is the NED room position. An AHRS estimate has no position: it is written as 0.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"

namespace quadnav::app {
namespace {

namespace fs = std::filesystem;

// The path a summary.json names as its reference ("reference": "..."), if any.
std::optional<std::string> reference_in_summary(const fs::path& summary) {
  std::ifstream in(summary);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  static const std::regex kKey(R"re("reference"\s*:\s*"((?:[^"\\]|\\.)*)")re");
  std::smatch m;
  if (!std::regex_search(text, m, kKey)) return std::nullopt;
  return m[1].str();
}

struct TumStats {
  std::size_t rows{0};
  bool has_position{false};
};

// One TUM file from a CSV with t_s, optionally x_m/y_m/z_m, and qw..qz or phi/theta/psi_rad.
// Rows without an attitude are skipped (and counted in the header).
TumStats write_tum(const std::string& csv_path, const std::string& tum_path, const std::string& what) {
  const io::CsvTable t = io::read_csv(csv_path);
  const auto ct = t.column("t_s");
  if (!ct) throw io::InputError(csv_path, 1, "t_s", "column missing");
  const auto cx = t.column("x_m"), cy = t.column("y_m"), cz = t.column("z_m");
  const auto cqw = t.column("qw"), cqx = t.column("qx"), cqy = t.column("qy"), cqz = t.column("qz");
  const auto cphi = t.column("phi_rad"), ctheta = t.column("theta_rad"), cpsi = t.column("psi_rad");
  const bool has_q = cqw && cqx && cqy && cqz;
  const bool has_euler = cphi && ctheta && cpsi;
  if (!has_q && !has_euler) {
    throw io::InputError(csv_path, 1, "phi_rad", "no attitude columns (phi_rad, theta_rad, psi_rad or qw, qx, qy, qz)");
  }
  const bool has_pos = cx && cy && cz;
  std::string body;
  TumStats st;
  st.has_position = has_pos;
  std::size_t skipped = 0;
  for (const auto& r : t.rows) {
    Eigen::Quaterniond q;
    if (has_q && !std::isnan(r[*cqw]) && !std::isnan(r[*cqx]) && !std::isnan(r[*cqy]) && !std::isnan(r[*cqz])) {
      q = Eigen::Quaterniond(r[*cqw], r[*cqx], r[*cqy], r[*cqz]).normalized();
    } else if (has_euler && !std::isnan(r[*cphi]) && !std::isnan(r[*ctheta]) && !std::isnan(r[*cpsi])) {
      q = math::quat_from_euler(Eigen::Vector3d(r[*cphi], r[*ctheta], r[*cpsi]));
    } else {
      ++skipped;
      continue;
    }
    Eigen::Vector3d p(0, 0, 0);
    if (has_pos) {
      p = Eigen::Vector3d(r[*cx], r[*cy], r[*cz]);
      if (p.hasNaN()) {
        ++skipped;
        continue;
      }
    }
    body += fmt::format("{} {} {} {} {} {} {} {}\n", io::format_double(r[*ct]), io::format_double(p.x()),
                        io::format_double(p.y()), io::format_double(p.z()), io::format_double(q.x()),
                        io::format_double(q.y()), io::format_double(q.z()), io::format_double(q.w()));
    ++st.rows;
  }
  std::string head;
  head += fmt::format("# {} from {} (quadnav export --tum)\n", what, csv_path);
  head += "# t x y z qx qy qz qw: t [s]; position of the CoG in the NED room frame [m]";
  head += has_pos ? "\n" : " (none in the source: written as 0)\n";
  head += "# quaternion of R_ned_body (body FRD -> NED), Hamilton, scalar last\n";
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
        if (const auto r = reference_in_summary(dir / "summary.json")) reference = *r;
      }
      if (!reference.empty() && !fs::exists(reference)) {
        throw io::InputError(reference, 0, "--reference", "file not found");
      }
      const bool has_estimate = fs::exists(estimate);
      if (!has_estimate && reference.empty()) {
        throw io::InputError(opt->dir, 0, "dir", "nothing to export: no estimate.csv, truth.csv or reference.csv");
      }
      const std::string out = opt->out.empty() ? opt->dir : opt->out;
      make_output_dir(out);
      if (has_estimate) {
        const TumStats st = write_tum(estimate.string(), out + "/estimate.tum", "estimate");
        if (!global.quiet) {
          fmt::print("wrote {}/estimate.tum ({} poses{})\n", out, st.rows,
                     st.has_position ? "" : ", attitude only: position 0");
        }
      }
      if (!reference.empty()) {
        const TumStats st = write_tum(reference, out + "/truth.tum", "truth/reference");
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
