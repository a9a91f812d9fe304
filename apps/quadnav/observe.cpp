// quadnav observe --filter ahrs|full [--ir X1,Y1,Z1] [--all] [--scenario S.yaml] [--every SECONDS]
//                 [--trajectory TRUTH.csv [--every-n N]] [--out DIR]
// Observability (6-2-1, 6-2-4) along a flown scenario (the built-in default flight unless given):
// rank of W = [H; HF; ...; HF^(n-1)] by SVD with a 1e-10 relative tolerance, and the condition
// number, at the true states and IMU inputs of the flight (generic states; an exactly level hover
// with zero biases is a special point where even six sensors give rank 14).
// With --trajectory the states are the rows of a truth.csv (every N-th row; the specific force,
// which truth.csv does not hold, from central differences of the earth-frame velocity — it does
// not enter F of the navigation model, only the gyro input does, but the input is kept whole), and
// --out DIR writes DIR/observability.csv (t_s, rank, states, condition, and per state its share of
// the unobservable direction, unobservable_<state>) for `quadnav report`.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/estimation/log_setup.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/estimation/runner.hpp"
#include "quadnav/io/config.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/records/reference.hpp"
#include "quadnav/replay/setup.hpp"
#include "quadnav/sim/flight_points.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::app {
namespace {

using Linearisation = sim::NavLinearisation;

struct Along {
  int min_rank{1000}, max_rank{0};
  double median_condition{0.0};
  double max_condition{0.0};
  std::size_t points{0};
};

// The report at each point of the flight, with the IR set `mask`.
std::vector<estimation::ObservabilityReport> reports_along(const std::vector<sim::FlightPoint>& pts,
                                                           const estimation::FullSetup& setup, estimation::IrMask mask) {
  std::vector<estimation::NavModel::StateVector> xs;
  std::vector<estimation::NavModel::InputVector> us;
  for (const auto& p : pts) {
    const Linearisation l = sim::nav_linearisation(p);
    xs.push_back(l.x);
    us.push_back(l.u);
  }
  return estimation::full_observability_along(setup, xs, us, mask);
}

// The ranks' range and the condition numbers' upper median and maximum over the reports.
Along summarise(const std::vector<estimation::ObservabilityReport>& reports) {
  Along a;
  std::vector<double> conds;
  for (const auto& r : reports) {
    a.min_rank = std::min(a.min_rank, r.rank);
    a.max_rank = std::max(a.max_rank, r.rank);
    conds.push_back(r.condition);
  }
  std::sort(conds.begin(), conds.end());
  a.points = conds.size();
  a.median_condition = conds.empty() ? 0.0 : conds[conds.size() / 2];
  a.max_condition = conds.empty() ? 0.0 : conds.back();
  return a;
}

// DIR/observability.csv: per point the rank, the state count, the condition number and, per state
// (estimate.csv's column names, NavIndex order), its share of W's null space where it is part of
// the unobservable direction (unobservable_states), else an empty cell.
void write_observability_csv(const std::string& dir, const std::vector<double>& t_s,
                             const std::vector<estimation::ObservabilityReport>& reports) {
  make_output_dir(dir);
  const std::vector<std::string>& names = estimation::full_filter_schema().states;
  std::vector<std::string> columns = {"t_s", "rank", "states", "condition"};
  for (const std::string& n : names) columns.push_back("unobservable_" + n);
  io::CsvWriter csv(dir + "/observability.csv", columns);
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const auto& r = reports[i];
    // An infinite condition number (sigma_min = 0) is an empty cell: the CSV readers reject "inf".
    const std::optional<double> cond = std::isfinite(r.condition) ? std::optional<double>(r.condition) : std::nullopt;
    std::vector<std::optional<double>> cells = {t_s[i], static_cast<double>(r.rank), static_cast<double>(r.states), cond};
    cells.resize(columns.size());
    const Eigen::VectorXd share = estimation::unobservable_shares(r);
    for (const int s : estimation::unobservable_states(share)) cells[4 + static_cast<std::size_t>(s)] = share(s);
    csv.row(cells);
  }
  csv.commit();
}

}  // namespace

void add_observe(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string filter{"full"}, ir, scenario, trajectory, meta, out;
    bool all{false};
    double every_s{1.0};
    std::size_t every_n{0};  // 0: about 10 Hz
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("observe", "Observability rank and condition number along a flight");
  sub->add_option("--filter", opt->filter, "ahrs | full (default: full)")->check(CLI::IsMember({"ahrs", "full"}));
  sub->add_option("--ir", opt->ir, "IR sensors of the full filter, e.g. X1,Y1,Z1 (default: every IR sensor of the flight)");
  sub->add_flag("--all", opt->all, "The table of all 63 IR subsets");
  sub->add_option("--scenario", opt->scenario, "Scenario to fly (default: the built-in default flight)");
  sub->add_option("--every", opt->every_s, "Seconds between evaluated points of the flight (>= 0.001)")
      ->check(CLI::Range(io::limits::kMinSpacing_s, io::limits::kMaxMagnitude));
  sub->add_option("--trajectory", opt->trajectory,
                  "truth.csv whose rows are the states (full filter; instead of flying the scenario)");
  sub->add_option("--meta", opt->meta, "With --trajectory: the log's metadata (default: beside it, docs/log-format.md)");
  sub->add_option("--every-n", opt->every_n, "With --trajectory: every N-th row (default: about 10 Hz)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", opt->out,
                  "Write DIR/observability.csv (t_s, rank, states, condition, unobservable_<state>) per point; with --all "
                  "DIR/observability_sets.csv, the table");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const sim::Scenario s = opt->scenario.empty() ? sim::default_scenario() : sim::load_scenario(opt->scenario);
      if (!opt->trajectory.empty() && (opt->filter != "full" || opt->all)) {
        throw io::InputError("", 0, "--trajectory", "works with --filter full and one --ir set (not --all)");
      }
      if (!opt->out.empty() && opt->filter != "full") {
        throw io::InputError("", 0, "--out", "works with --filter full (one --ir set, or --all)");
      }
      if (!opt->meta.empty() && opt->trajectory.empty()) {
        throw io::InputError("", 0, "--meta", "goes with --trajectory (a flown scenario's setup is the scenario's)");
      }
      // The flight's world: a logged flight's metadata, or what the scenario's logs would carry.
      std::optional<records::LogMetadata> meta;
      if (!opt->trajectory.empty()) {
        meta = opt->meta.empty() ? records::find_metadata(opt->trajectory) : records::read_metadata(opt->meta);
        if (!meta && !global.quiet) {
          fmt::print("note: no metadata beside {} (looked for {}): the room and IR mounting are the scenario's\n",
                     opt->trajectory, records::metadata_path_for(opt->trajectory));
        }
      }
      if (!meta) meta = sim::log_metadata(s);
      estimation::FullSetup setup;
      estimation::apply_metadata(*meta, setup);
      const replay::IrRequest request = replay::ir_request(opt->ir, "--ir");
      const std::string flight = opt->trajectory.empty() ? "the flight '" + s.name + "'" : "the log " + meta->file;
      if (!opt->trajectory.empty()) {
        const estimation::IrMask mask = replay::requested_ir(request, meta->ir_mask(), flight);
        std::size_t every_n = opt->every_n;
        const records::ReferenceLog truth = records::read_reference_log(opt->trajectory);
        if (!truth.skipped.empty() && !global.quiet) {
          fmt::print("skipped {} rows of {} (first: line {}, {})\n", truth.skipped.size(), opt->trajectory,
                     truth.skipped.front().line, truth.skipped.front().reason);
        }
        const auto tp = sim::trajectory_points(truth, every_n, setup.gravity_m_s2);
        std::vector<estimation::NavModel::StateVector> xs;
        std::vector<estimation::NavModel::InputVector> us;
        std::vector<double> ts;
        for (const auto& p : tp) {
          xs.push_back(p.l.x);
          us.push_back(p.l.u);
          ts.push_back(p.t_s);
        }
        const auto reports = estimation::full_observability_along(setup, xs, us, mask);
        const Along a = summarise(reports);
        if (!global.quiet) {
          fmt::print("observability along {} (every {}. row, {} points), relative SVD tolerance 1e-10\n",
                     opt->trajectory, every_n, reports.size());
          fmt::print("full, IR {}: rank {} (min) .. {} (max) of 15\n", estimation::ir_mask_name(mask), a.min_rank,
                     a.max_rank);
        }
        if (!opt->out.empty()) {
          write_observability_csv(opt->out, ts, reports);
          if (!global.quiet) fmt::print("wrote {}/observability.csv\n", opt->out);
        }
        return 0;
      }
      const auto pts = sim::sample_flight(s, opt->every_s);
      if (!global.quiet) {
        fmt::print("observability along '{}' ({}), {} points every {} s, relative SVD tolerance 1e-10\n", s.name,
                   s.source, pts.size(), opt->every_s);
      }
      if (opt->filter == "ahrs") {
        estimation::AhrsSetup as;
        estimation::apply_metadata(*meta, as);
        int min_rank = 100, max_rank = 0;
        double max_cond = 0;
        for (const auto& p : pts) {
          estimation::AhrsModel::StateVector x;
          x << vehicle::euler_rad(p.truth), p.gyro_bias_rad_s;
          const Eigen::Vector3d u = p.truth.rate_body_rad_s + p.gyro_bias_rad_s;
          const auto r = estimation::ahrs_observability(as, x, u);
          min_rank = std::min(min_rank, r.rank);
          max_rank = std::max(max_rank, r.rank);
          max_cond = std::max(max_cond, r.condition);
        }
        if (!global.quiet) {
          fmt::print("ahrs: rank {} (min) .. {} (max) of 6, max condition number {:.3g}\n", min_rank, max_rank, max_cond);
        }
        return 0;
      }
      if (opt->all) {
        if (!global.quiet) {
          fmt::print("{:<20s} {:>7s} {:>9s} {:>9s} {:>12s} {:>12s}\n", "IR set", "sensors", "min rank", "max rank",
                     "median cond", "max cond");
        }
        // DIR/observability_sets.csv: the table, with sweep.csv's column names for the same numbers;
        // an infinite condition number (sigma_min = 0) is an empty cell, as in observability.csv.
        const auto cell = [](double v) { return std::isfinite(v) ? io::format_double(v) : std::string(); };
        std::string csv = "set,mask,n_sensors,rank_min,rank_max,condition_median,condition_max\n";
        for (estimation::IrMask m = 1; m <= estimation::kAllIr; ++m) {
          const Along a = summarise(reports_along(pts, setup, m));
          if (!global.quiet) {
            fmt::print("{:<20s} {:>7d} {:>9d} {:>9d} {:>12.3g} {:>12.3g}\n", estimation::ir_mask_name(m),
                       __builtin_popcount(m), a.min_rank, a.max_rank, a.median_condition, a.max_condition);
          }
          csv += fmt::format("{},{},{},{},{},{},{}\n", estimation::ir_mask_name(m), m, __builtin_popcount(m), a.min_rank,
                             a.max_rank, cell(a.median_condition), cell(a.max_condition));
        }
        if (!opt->out.empty()) {
          make_output_dir(opt->out);
          io::write_text_file(opt->out + "/observability_sets.csv", csv);
          if (!global.quiet) fmt::print("wrote {}/observability_sets.csv\n", opt->out);
        }
        return 0;
      }
      const estimation::IrMask mask = replay::requested_ir(request, meta->ir_mask(), flight);
      const auto reports = reports_along(pts, setup, mask);
      const Along a = summarise(reports);
      if (!global.quiet) {
        fmt::print("full, IR {}: rank {} (min) .. {} (max) of 15, condition number median {:.3g}, max {:.3g}\n",
                   estimation::ir_mask_name(mask), a.min_rank, a.max_rank, a.median_condition, a.max_condition);
      }
      if (!opt->out.empty()) {
        std::vector<double> ts;
        for (const auto& p : pts) ts.push_back(p.t_s);
        write_observability_csv(opt->out, ts, reports);
        if (!global.quiet) fmt::print("wrote {}/observability.csv\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
