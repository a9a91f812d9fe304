// quadnav export DIR --tum [--enu] | --ulog [--reference REF.csv] [--out OUTDIR]
// Trajectories and logs for the tools users already have:
//  - the TUM format `t x y z qx qy qz qw` that evo reads (space separated, '#' comment lines,
//    Hamilton quaternion with the scalar last). The quaternion is that of R_ned_body (body FRD to
//    the NED room frame, docs/conventions.md); the position is the NED room position. An AHRS
//    estimate has no position: it is written as 0. With --enu (estimate_enu.tum, truth_enu.tum) the
//    same poses in the ENU/FLU convention of ROS (REP 103) that evo's examples use: the rotation
//    is written out at enu_pose() below and in docs/log-format.md, "Exporting a ULog".
//  - a ULog (run.ulg) for PlotJuggler, Flight Review and pyulog: ulog::export_px4.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/records/metadata.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/records/tables.hpp"
#include "quadnav/ulog/px4_export.hpp"
#include "quadnav/ulog/reader.hpp"
#include "build_info.hpp"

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

// The ENU world (x east, y north, z up) and FLU body (x forward, y left, z up) of ROS REP 103 from
// quadnav's NED room frame and FRD body (docs/conventions.md):
//   p_enu = R_enu_ned p_ned = (p_e, p_n, -p_d),  R_enu_ned = [0 1 0; 1 0 0; 0 0 -1]
//   R_enu_flu = R_enu_ned R_ned_frd R_frd_flu,   R_frd_flu = diag(1, -1, -1)
// As quaternions: q_enu_ned = (w 0, x 1/sqrt2, y 1/sqrt2, z 0), a half turn about the axis
// (1, 1, 0)/sqrt2; q_frd_flu = (w 0, x 1, y 0, z 0), a half turn about x; q_enu_flu = q_enu_ned
// q_ned_frd q_frd_flu. The room's x axis is "north" here: ENU of the room frame, not of the earth
// (psi_room_rad of the metadata turns the room to true north).
struct Pose {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};
Pose enu_pose(const Eigen::Vector3d& p_ned, const Eigen::Quaterniond& q_ned_frd) {
  const Eigen::Quaterniond q_enu_ned(0.0, M_SQRT1_2, M_SQRT1_2, 0.0);
  const Eigen::Quaterniond q_frd_flu(0.0, 1.0, 0.0, 0.0);
  return {Eigen::Vector3d(p_ned.y(), p_ned.x(), -p_ned.z()), q_enu_ned * q_ned_frd * q_frd_flu};
}

// One TUM file from a CSV with t_s, optionally x_m/y_m/z_m, and qw..qz or phi/theta/psi_rad (read
// as a reference: records::parse_reference_log). Rows without a complete pose are skipped (and
// counted in the header).
TumStats write_tum(const std::string& csv_path, const std::string& tum_path, const std::string& what,
                   const std::optional<records::LogMetadata>& meta, bool enu) {
  const io::CsvTable table = io::read_csv(csv_path);
  if (!table.column("qw") && !table.column("phi_rad")) {
    throw io::InputError(csv_path, 1, "phi_rad", "no attitude columns (phi_rad, theta_rad, psi_rad or qw, qx, qy, qz)");
  }
  const records::ReferenceLog log = records::parse_reference_log(table);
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
    Pose pose{r.position_ned_m.value_or(Eigen::Vector3d::Zero()), *r.q_ned_body};
    if (enu) pose = enu_pose(pose.p, pose.q);
    const Eigen::Vector3d& p = pose.p;
    const Eigen::Quaterniond& q = pose.q;
    body += fmt::format("{} {} {} {} {} {} {} {}\n", exact_seconds(r.time_us), io::format_double(p.x()),
                        io::format_double(p.y()), io::format_double(p.z()), io::format_double(q.x()),
                        io::format_double(q.y()), io::format_double(q.z()), io::format_double(q.w()));
    ++st.rows;
  }
  std::string head;
  head += fmt::format("# {} from {} (quadnav export --tum{})\n", what, csv_path, enu ? " --enu" : "");
  head += fmt::format("# t x y z qx qy qz qw: t [s]; position of the CoG in the {} room frame [m]", enu ? "ENU" : "NED");
  head += st.has_position ? "\n" : " (none in the source: written as 0)\n";
  if (enu) {
    head += "# ENU = (y, x, -z) of the NED room frame; quaternion of R_enu_flu = R_enu_ned R_ned_frd R_frd_flu\n";
    head += "# (body FLU -> ENU; q_enu_ned = (0, 1/sqrt2, 1/sqrt2, 0), q_frd_flu = (0, 1, 0, 0) as w x y z), Hamilton, scalar last\n";
  } else {
    head += "# quaternion of R_ned_body (body FRD -> NED), Hamilton, scalar last\n";
  }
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

// A run's file: DIR/name, else beside the sensors the estimate ran on (an estimate's directory
// holds estimate.csv only; its sensors.csv, commands.csv are where summary.json says).
std::string run_file(const fs::path& dir, const std::optional<std::string>& sensors, const char* name) {
  if (fs::exists(dir / name)) return (dir / name).string();
  if (sensors && fs::exists(fs::path(*sensors).parent_path() / name)) return (fs::path(*sensors).parent_path() / name).string();
  return {};
}

}  // namespace

void add_export(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string dir, out, reference;
    bool tum{false}, enu{false}, ulog{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("export", "Write a run's trajectories and logs for other tools (TUM for evo, ULog for PlotJuggler and Flight Review)");
  sub->add_option("dir", opt->dir, "Directory of `estimate` (estimate.csv) and/or `simulate` (truth.csv)")->required();
  sub->add_flag("--tum", opt->tum, "TUM trajectories: estimate.tum and truth.tum (t x y z qx qy qz qw)");
  sub->add_flag("--enu", opt->enu,
                "With --tum: the poses in ENU/FLU (ROS REP 103, evo's examples): estimate_enu.tum, truth_enu.tum");
  sub->add_flag("--ulog", opt->ulog,
                "A PX4 ULog of the run (sensors, estimate with sigma and innovations, truth, commands): run.ulg");
  sub->add_option("--reference", opt->reference,
                  "truth.csv or reference.csv for truth.tum and the ULog's ground truth (default: DIR/truth.csv, "
                  "DIR/reference.csv, or the reference summary.json names)");
  sub->add_option("--out", opt->out, "Output directory (default: DIR)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      if (opt->enu && !opt->tum) throw io::InputError("", 0, "--enu", "--enu is an option of --tum");
      if (!opt->tum && !opt->ulog) throw io::InputError("", 0, "--tum", "choose a format: --tum and/or --ulog");
      const fs::path dir(opt->dir);
      if (!fs::is_directory(dir)) throw io::InputError(opt->dir, 0, "dir", "not a directory");
      const std::string summary = (dir / "summary.json").string();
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
        if (const auto r = path_in_summary(summary, "reference")) reference = *r;
      }
      if (!reference.empty() && !fs::exists(reference)) {
        throw io::InputError(reference, 0, "--reference", "file not found");
      }
      const bool has_estimate = fs::exists(estimate);
      const std::optional<std::string> summary_sensors = path_in_summary(summary, "sensors");
      const std::string sensors = run_file(dir, summary_sensors, "sensors.csv");
      if (!has_estimate && reference.empty() && (!opt->ulog || sensors.empty())) {
        throw io::InputError(opt->dir, 0, "dir", "nothing to export: no estimate.csv, truth.csv or reference.csv");
      }
      // The log's metadata: DIR/meta.yaml (simulate), else beside the sensors the estimate ran on.
      std::optional<records::LogMetadata> meta;
      if (fs::exists(dir / "meta.yaml")) {
        meta = records::read_metadata((dir / "meta.yaml").string());
      } else if (summary_sensors) {
        meta = records::find_metadata(*summary_sensors);
      }
      if (!meta && !reference.empty()) meta = records::find_metadata(reference);
      const std::string out = opt->out.empty() ? opt->dir : opt->out;
      make_output_dir(out);
      const std::string suffix = opt->enu ? "_enu.tum" : ".tum";
      const char* attitude_only = ", attitude only: position 0";
      if (opt->tum && has_estimate) {
        const TumStats st = write_tum(estimate.string(), out + "/estimate" + suffix, "estimate", meta, opt->enu);
        if (!global.quiet) fmt::print("wrote {}/estimate{} ({} poses{})\n", out, suffix, st.rows, st.has_position ? "" : attitude_only);
      }
      if (opt->tum && !reference.empty()) {
        const TumStats st = write_tum(reference, out + "/truth" + suffix, "truth/reference", meta, opt->enu);
        if (!global.quiet) {
          fmt::print("wrote {}/truth{} ({} poses{}) from {}\n", out, suffix, st.rows, st.has_position ? "" : attitude_only,
                     reference);
        }
      }
      if (opt->ulog) {
        ulog::ExportSources src;
        src.sensors = sensors;
        src.estimate = has_estimate ? estimate.string() : std::string();
        src.truth = reference;
        src.commands = run_file(dir, summary_sensors, "commands.csv");
        src.meta = meta;
        src.software = build_version();
        src.description = opt->dir;
        src.verdict = path_in_summary(summary, "verdict").value_or("");
        ulog::Export e = ulog::export_px4(src);
        // Read back before it is written: our own reader must take every byte of it. A refusal is
        // the writer's fault, not the input's: an internal error (exit 1), and no file. The bytes
        // move into the log read back (ulog::parse keeps them), which writes them.
        ulog::Log back;
        try {
          back = ulog::parse(std::move(e.bytes), out + "/run.ulg");
        } catch (const ulog::FormatError& bad) {
          throw std::runtime_error(std::string("the written ULog does not read back: ") + bad.what());
        }
        io::write_text_file(out + "/run.ulg", back.bytes);
        if (!global.quiet) {
          fmt::print("wrote {}/run.ulg ({} bytes, {} topic instances, {} data messages; PX4 time = t_s * 1e6 + {})\n", out,
                     back.bytes.size(), e.topics.size(), back.data_messages, e.time_origin_us);
          for (const ulog::ExportedTopic& t : e.topics) {
            fmt::print("  {}{} {} messages <- {}\n", t.name, t.multi_id ? fmt::format("[{}]", t.multi_id) : std::string(),
                       t.messages, t.source);
          }
        }
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
