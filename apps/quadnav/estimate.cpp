// quadnav estimate SENSORS.csv [--reference REF.csv] --filter ahrs|full [--ir X1,...] [--config F.yaml] --out DIR

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/replay/estimate.hpp"
#include "quadnav/replay/setup.hpp"

namespace quadnav::app {

namespace {

// The first five rows a reader skipped, with their line and reason, and how many there were.
void print_skipped(const std::string& file, const std::vector<io::SkippedRow>& skipped) {
  for (std::size_t i = 0; i < skipped.size(); ++i) {
    fmt::print("  skipped {}:{}: {}\n", file, skipped[i].line, skipped[i].reason);
    if (i >= 4) {
      fmt::print("  ... ({} in all)\n", skipped.size());
      break;
    }
  }
}

}  // namespace

void add_estimate(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string sensors, reference, filter{"full"}, ir, config, meta, out;
    std::string profile, window;
    bool override_metadata{false};
    bool strict{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("estimate", "Run the AHRS or the full navigation filter over a sensors.csv");
  sub->add_option("sensors", opt->sensors, "sensors.csv (design schema)")->required();
  sub->add_option("--reference", opt->reference, "truth.csv or reference.csv to score against");
  sub->add_option("--filter", opt->filter, "ahrs | full (default: full, the 15-state filter)")->check(CLI::IsMember({"ahrs", "full"}));
  sub->add_option("--ir", opt->ir, "IR sensors the full filter uses, e.g. X1,Y1,Z1 (default: every IR sensor the log has)");
  sub->add_option("--config", opt->config, "estimation config YAML (configs/estimate.yaml)");
  sub->add_option("--meta", opt->meta,
                  "the log's metadata (default: beside the log, e.g. meta.yaml for sensors.csv; docs/log-format.md)");
  sub->add_flag("--override-metadata", opt->override_metadata,
                "use the config's room / field / IMU limits where they contradict the log's metadata (reported)");
  sub->add_option("--profile", opt->profile,
                  "protections: robust (default: gates, IR plausibility, supervisor, fusion timeout) or thesis "
                  "(none, the thesis reproduction; = configs/thesis.yaml); the base --config is read over")
      ->check(CLI::IsMember({"robust", "thesis"}));
  sub->add_option("--window", opt->window,
                  "replay only the log's rows in FROM:TO [s] (either side may be empty), or `reference`: where the "
                  "reference has a position or an attitude");
  sub->add_flag("--strict", opt->strict, "exit with code 3 when the run's verdict is invalid");
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      check_summary_owner(opt->out, "estimate");  // before the run: refuse at once, not after it
      replay::EstimateConfig cfg = replay::base_estimate_config(
          opt->filter == "ahrs" ? replay::FilterKind::kAhrs : replay::FilterKind::kFull, opt->profile, opt->config);
      const replay::IrRequest ir = replay::ir_request(opt->ir, "--ir");
      records::SensorLog log = records::read_sensor_log(opt->sensors);
      const std::optional<records::LogMetadata> meta =
          opt->meta.empty() ? records::find_metadata(opt->sensors) : records::read_metadata(opt->meta);
      const replay::SetupReport setup =
          replay::resolve_setup(cfg, meta ? &*meta : nullptr, &log, ir, opt->override_metadata);
      std::optional<records::ReferenceLog> ref;
      if (!opt->reference.empty()) ref = records::read_reference_log(opt->reference);
      std::optional<std::pair<double, double>> window;
      if (!opt->window.empty()) window = replay::apply_window(log, opt->window, ref ? &*ref : nullptr);
      replay::EstimateRun result = replay::run_estimate(log, cfg, ref ? &*ref : nullptr);
      result.summary.window_s = window;
      result.summary.setup = setup.json(cfg);
      // summary.json names its inputs by absolute path, so `quadnav report` finds them from anywhere.
      result.summary.sensors_file = std::filesystem::absolute(opt->sensors).lexically_normal().string();
      if (ref) result.summary.reference_file = std::filesystem::absolute(opt->reference).lexically_normal().string();
      make_output_dir(opt->out);
      replay::write_estimate(result, opt->out);
      if (!global.quiet) {
        const auto& s = result.summary;
        constexpr double kDeg = 180.0 / std::numbers::pi;
        fmt::print("{} filter over {}: {} rows ({} input rows skipped)\n", s.filter, opt->sensors, s.rows, s.skipped_rows);
        if (window) fmt::print("window {:.6g} to {:.6g} s of the log (--window {})\n", window->first, window->second, opt->window);
        if (s.imu_delay_s != 0.0) {
          fmt::print("IMU read {:.6g} s after each row's time (imu_delay_s); {} gyro or accelerometer cells had no "
                     "sample to read\n",
                     s.imu_delay_s, s.imu_cells_unread);
        }
        if (!setup.metadata_file.empty()) fmt::print("setup from the log's metadata {}\n", setup.metadata_file);
        for (const auto& o : setup.overrides) fmt::print("override: {}\n", o);
        for (const auto& n : setup.notes) fmt::print("note: {}\n", n);
        print_skipped(log.file, log.skipped);
        if (ref) print_skipped(ref->file, ref->skipped);
        if (ref) {
          if (!std::isnan(s.position_rmse_m)) fmt::print("position RMSE {:.3f} m\n", s.position_rmse_m);
          // The attitude RMSE is the whole angle of the error (the BROAD metric) here, in sweep, report and
          // simulate's in-loop figures alike; the Euler angles' RMS is printed as what it is.
          if (!std::isnan(s.attitude_total_rmse_rad)) {
            fmt::print("attitude RMSE {:.2f} deg (the error's whole angle, BROAD metric: heading {:.2f} deg, inclination "
                       "{:.2f} deg)\n",
                       s.attitude_total_rmse_rad * kDeg, s.attitude_heading_rmse_rad * kDeg,
                       s.attitude_inclination_rmse_rad * kDeg);
          }
          if (!std::isnan(s.euler_rms_rad)) fmt::print("Euler angles RMS {:.2f} deg (over roll, pitch, yaw)\n", s.euler_rms_rad * kDeg);
          if (!std::isnan(s.mean_nees)) {
            fmt::print("mean NEES {:.2f} ({} states; 95 % bounds for a consistent filter [{:.2f}, {:.2f}])\n", s.mean_nees,
                       s.nees_dof, s.nees_bounds.lower, s.nees_bounds.upper);
          }
          for (const auto& [name, c] : {std::pair{"attitude", &s.attitude_consistency}, std::pair{"position", &s.position_consistency}}) {
            if (c->rows == 0) continue;
            fmt::print("{} NEES (3 dof): mean {:.2f}, {:.1f} % of {} scored rows inside the 99 % bound of a row\n", name,
                       c->mean_nees, 100.0 * c->inside_99, c->rows);
          }
        }
        for (const auto& k : s.measurements) {
          if (k.accepted + k.rejected + k.invalid + k.ambiguous == 0) continue;
          fmt::print("  {:6s} accepted {:6d} rejected {:4d} invalid {:3d}", k.name, k.accepted, k.rejected, k.invalid);
          if (s.engine == "ukf") fmt::print(" ambiguous {:3d}", k.ambiguous);
          fmt::print("  mean NIS {:.2f} (dof {}, 95 % [{:.2f}, {:.2f}])\n", k.mean_nis, k.dof, k.nis_bounds.lower,
                     k.nis_bounds.upper);
        }
        fmt::print("wrote {0}/estimate.csv {0}/summary.json{1}\n", opt->out,
                   result.error_rows.empty() ? std::string() : " " + opt->out + "/errors.csv");
      }
      // The verdict is the last line (with -q, summary.json and --strict's exit code carry it).
      if (!global.quiet) fmt::print("{}\n", result.summary.verdict.line());
      if (opt->strict && result.summary.verdict.verdict == estimation::Verdict::kInvalid) return 3;
      return 0;
    };
  });
}

}  // namespace quadnav::app
