// quadnav observe --filter ahrs|full [--ir X1,Y1,Z1] [--all] [--scenario S.yaml] [--every SECONDS]
//                 [--trajectory TRUTH.csv [--every-n N]] [--out DIR]
// Observability (6-2-1, 6-2-4) along a flown scenario (the built-in default flight unless given):
// rank of W = [H; HF; ...; HF^(n-1)] by SVD with a 1e-10 relative tolerance, and the condition
// number, at the true states and IMU inputs of the flight (generic states; an exactly level hover
// with zero biases is a special point where even six sensors give rank 14).
// With --trajectory the states are the rows of a truth.csv (every N-th row; the specific force,
// which truth.csv does not hold, from central differences of the earth-frame velocity — it does
// not enter F of the navigation model, only the gyro input does, but the input is kept whole), and
// --out DIR writes DIR/observability.csv (t_s, rank, states, condition) for `quadnav report`.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/csv.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/math/kinematics.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/sim/flight_points.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::app {
namespace {

struct Linearisation {
  estimation::NavModel::StateVector x;
  estimation::NavModel::InputVector u;
};

Linearisation nav_point(const sim::FlightPoint& p) {
  Linearisation l;
  const Eigen::Vector3d euler = vehicle::euler_rad(p.truth);
  l.x << p.truth.position_ned_m, p.truth.velocity_body_m_s, p.acc_bias_m_s2, euler, p.gyro_bias_rad_s;
  l.u << p.truth.rate_body_rad_s + p.gyro_bias_rad_s, p.specific_force_body_m_s2 + p.acc_bias_m_s2;  // (5-2), (5-5)
  return l;
}

struct Along {
  int min_rank{1000}, max_rank{0};
  double median_condition{0.0};
  double max_condition{0.0};
  std::size_t points{0};
};

Along along_flight(const std::vector<sim::FlightPoint>& pts, const estimation::FullSetup& setup,
                   estimation::IrMask mask) {
  Along a;
  std::vector<double> conds;
  for (const auto& p : pts) {
    const Linearisation l = nav_point(p);
    const auto r = estimation::full_observability(setup, l.x, l.u, mask);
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

struct TimedPoint {
  double t_s{0.0};
  Linearisation l;
};

// The linearisation points of a truth.csv (or a reference.csv with the same columns): every
// n-th row. Biases default to zero when the file has none.
// every_n == 0: about 10 Hz from the mean row spacing (set to the value used).
std::vector<TimedPoint> points_from_truth(const std::string& file, std::size_t& every_n, double gravity_m_s2) {
  const io::CsvTable t = io::read_csv(file);
  auto need = [&](const char* name) {
    const auto c = t.column(name);
    if (!c) throw io::InputError(file, 1, name, "column missing (the trajectory needs position, body velocity and Euler angles)");
    return *c;
  };
  auto maybe = [&](const char* name) { return t.column(name); };
  const std::size_t ct = need("t_s");
  const std::size_t cx[3] = {need("x_m"), need("y_m"), need("z_m")};
  const std::size_t cv[3] = {need("u_m_s"), need("v_m_s"), need("w_m_s")};
  const std::size_t ce[3] = {need("phi_rad"), need("theta_rad"), need("psi_rad")};
  const std::size_t cw[3] = {need("p_rad_s"), need("q_rad_s"), need("r_rad_s")};
  const std::optional<std::size_t> cbg[3] = {maybe("gyro_bias_x_rad_s"), maybe("gyro_bias_y_rad_s"), maybe("gyro_bias_z_rad_s")};
  const std::optional<std::size_t> cba[3] = {maybe("acc_bias_x_m_s2"), maybe("acc_bias_y_m_s2"), maybe("acc_bias_z_m_s2")};
  const std::size_t n = t.rows.size();
  if (n < 3) throw io::InputError(file, 0, "t_s", "the trajectory needs at least 3 rows, has " + std::to_string(n));
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t c : {ct, cx[0], cx[1], cx[2], cv[0], cv[1], cv[2], ce[0], ce[1], ce[2], cw[0], cw[1], cw[2]}) {
      if (std::isnan(t.rows[k][c])) throw io::InputError(file, t.row_lines[k], t.columns[c], "empty cell");
    }
    if (k > 0 && !(t.rows[k][ct] > t.rows[k - 1][ct])) {
      throw io::InputError(file, t.row_lines[k], "t_s", "time not increasing");
    }
  }
  if (every_n == 0) {
    const double dt = (t.rows.back()[ct] - t.rows.front()[ct]) / static_cast<double>(n - 1);
    every_n = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / dt)));
  }
  auto vec = [&](std::size_t k, const std::size_t (&c)[3]) {
    return Eigen::Vector3d(t.rows[k][c[0]], t.rows[k][c[1]], t.rows[k][c[2]]);
  };
  auto opt_vec = [&](std::size_t k, const std::optional<std::size_t> (&c)[3]) {
    Eigen::Vector3d v(0, 0, 0);
    for (int i = 0; i < 3; ++i) {
      if (c[i] && !std::isnan(t.rows[k][*c[i]])) v(i) = t.rows[k][*c[i]];
    }
    return v;
  };
  auto rot = [&](std::size_t k) {
    const Eigen::Vector3d e = vec(k, ce);
    return Eigen::Matrix3d(math::dcm_from_euler(e(0), e(1), e(2)));
  };
  auto v_ned = [&](std::size_t k) { return Eigen::Vector3d(rot(k) * vec(k, cv)); };  // (3-4)
  std::vector<TimedPoint> pts;
  for (std::size_t k = 0; k < n; k += every_n) {
    // Central difference inside, one-sided at the ends.
    const std::size_t a = k == 0 ? 0 : k - 1;
    const std::size_t b = k + 1 < n ? k + 1 : k;
    const double dt = t.rows[b][ct] - t.rows[a][ct];
    const Eigen::Vector3d acc_ned = (v_ned(b) - v_ned(a)) / dt;
    const Eigen::Vector3d f_body = math::specific_force_body_from_ned(rot(k), acc_ned, gravity_m_s2);  // (5-4)
    const Eigen::Vector3d bg = opt_vec(k, cbg), ba = opt_vec(k, cba);
    TimedPoint p;
    p.t_s = t.rows[k][ct];
    p.l.x << vec(k, cx), vec(k, cv), ba, vec(k, ce), bg;
    p.l.u << vec(k, cw) + bg, f_body + ba;  // (5-2), (5-5)
    pts.push_back(p);
  }
  return pts;
}

void write_observability_csv(const std::string& dir, const std::vector<double>& t_s,
                             const std::vector<estimation::ObservabilityReport>& reports) {
  make_output_dir(dir);
  io::CsvWriter csv(dir + "/observability.csv", {"t_s", "rank", "states", "condition"});
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const auto& r = reports[i];
    // An infinite condition number (sigma_min = 0) is an empty cell: the CSV readers reject "inf".
    const std::optional<double> cond = std::isfinite(r.condition) ? std::optional<double>(r.condition) : std::nullopt;
    csv.row({t_s[i], static_cast<double>(r.rank), static_cast<double>(r.states), cond});
  }
  csv.commit();
}

}  // namespace

void add_observe(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string filter{"full"}, ir{"X1,X2,Y1,Y2,Z1,Z2"}, scenario, trajectory, out;
    bool all{false};
    double every_s{1.0};
    std::size_t every_n{0};  // 0: about 10 Hz
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("observe", "Observability rank and condition number along a flight");
  sub->add_option("--filter", opt->filter, "ahrs | full")->check(CLI::IsMember({"ahrs", "full"}));
  sub->add_option("--ir", opt->ir, "IR sensors of the full filter, e.g. X1,Y1,Z1");
  sub->add_flag("--all", opt->all, "The table of all 63 IR subsets");
  sub->add_option("--scenario", opt->scenario, "Scenario to fly (default: the built-in default flight)");
  sub->add_option("--every", opt->every_s, "Seconds between evaluated points of the flight")->check(CLI::PositiveNumber);
  sub->add_option("--trajectory", opt->trajectory,
                  "truth.csv whose rows are the states (full filter; instead of flying the scenario)");
  sub->add_option("--every-n", opt->every_n, "With --trajectory: every N-th row (default: about 10 Hz)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", opt->out, "Write DIR/observability.csv (t_s, rank, states, condition) per point");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const sim::Scenario s = opt->scenario.empty() ? sim::default_scenario() : sim::load_scenario(opt->scenario);
      if (!opt->trajectory.empty() && (opt->filter != "full" || opt->all)) {
        throw io::InputError("", 0, "--trajectory", "works with --filter full and one --ir set (not --all)");
      }
      if (!opt->out.empty() && (opt->filter != "full" || opt->all)) {
        throw io::InputError("", 0, "--out", "works with --filter full and one --ir set (not --all)");
      }
      estimation::FullSetup setup;
      setup.room = s.room;
      setup.gravity_m_s2 = s.vehicle.gravity_m_s2;
      setup.mag_inclination_rad = s.sensors.mag.inclination_rad;
      setup.mag_declination_rad = s.sensors.mag.declination_rad;
      for (int i = 0; i < 6; ++i) setup.ir_offsets_body_m[static_cast<std::size_t>(i)] = s.sensors.ir[static_cast<std::size_t>(i)].offset_body_m;
      if (!opt->trajectory.empty()) {
        estimation::IrMask mask = 0;
        try {
          mask = estimation::parse_ir_mask(opt->ir);
        } catch (const std::invalid_argument& e) {
          throw io::InputError("", 0, "--ir", e.what());
        }
        std::size_t every_n = opt->every_n;
        const auto tp = points_from_truth(opt->trajectory, every_n, setup.gravity_m_s2);
        std::vector<estimation::NavModel::StateVector> xs;
        std::vector<estimation::NavModel::InputVector> us;
        std::vector<double> ts;
        for (const auto& p : tp) {
          xs.push_back(p.l.x);
          us.push_back(p.l.u);
          ts.push_back(p.t_s);
        }
        const auto reports = estimation::full_observability_along(setup, xs, us, mask);
        int min_rank = 1000, max_rank = 0;
        for (const auto& r : reports) {
          min_rank = std::min(min_rank, r.rank);
          max_rank = std::max(max_rank, r.rank);
        }
        if (!global.quiet) {
          fmt::print("observability along {} (every {}. row, {} points), relative SVD tolerance 1e-10\n",
                     opt->trajectory, every_n, reports.size());
          fmt::print("full, IR {}: rank {} (min) .. {} (max) of 15\n", estimation::ir_mask_name(mask), min_rank,
                     max_rank);
        }
        if (!opt->out.empty()) {
          write_observability_csv(opt->out, ts, reports);
          if (!global.quiet) fmt::print("wrote {}/observability.csv\n", opt->out);
        }
        return 0;
      }
      const auto pts = sim::sample_flight(s, opt->every_s);
      fmt::print("observability along '{}' ({}), {} points every {} s, relative SVD tolerance 1e-10\n", s.name,
                 s.source, pts.size(), opt->every_s);
      if (opt->filter == "ahrs") {
        estimation::AhrsSetup as;
        as.room = setup.room;
        as.gravity_m_s2 = setup.gravity_m_s2;
        as.mag_inclination_rad = setup.mag_inclination_rad;
        as.mag_declination_rad = setup.mag_declination_rad;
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
        fmt::print("ahrs: rank {} (min) .. {} (max) of 6, max condition number {:.3g}\n", min_rank, max_rank, max_cond);
        return 0;
      }
      if (opt->all) {
        fmt::print("{:<20s} {:>7s} {:>9s} {:>9s} {:>12s} {:>12s}\n", "IR set", "sensors", "min rank", "max rank",
                   "median cond", "max cond");
        for (estimation::IrMask m = 1; m <= estimation::kAllIr; ++m) {
          const Along a = along_flight(pts, setup, m);
          fmt::print("{:<20s} {:>7d} {:>9d} {:>9d} {:>12.3g} {:>12.3g}\n", estimation::ir_mask_name(m),
                     __builtin_popcount(m), a.min_rank, a.max_rank, a.median_condition, a.max_condition);
        }
        return 0;
      }
      estimation::IrMask mask = 0;
      try {
        mask = estimation::parse_ir_mask(opt->ir);
      } catch (const std::invalid_argument& e) {
        throw io::InputError("", 0, "--ir", e.what());
      }
      const Along a = along_flight(pts, setup, mask);
      fmt::print("full, IR {}: rank {} (min) .. {} (max) of 15, condition number median {:.3g}, max {:.3g}\n",
                 estimation::ir_mask_name(mask), a.min_rank, a.max_rank, a.median_condition, a.max_condition);
      if (!opt->out.empty()) {
        std::vector<double> ts;
        std::vector<estimation::ObservabilityReport> reports;
        for (const auto& p : pts) {
          const Linearisation l = nav_point(p);
          ts.push_back(p.t_s);
          reports.push_back(estimation::full_observability(setup, l.x, l.u, mask));
        }
        write_observability_csv(opt->out, ts, reports);
        fmt::print("wrote {}/observability.csv\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
