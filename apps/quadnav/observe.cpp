// quadnav observe --filter ahrs|full [--ir X1,Y1,Z1] [--all] [--scenario S.yaml] [--every SECONDS]
// Observability (6-2-1, 6-2-4) along a flown scenario (the built-in default flight unless given):
// rank of W = [H; HF; ...; HF^(n-1)] by SVD with a 1e-10 relative tolerance, and the condition
// number, at the true states and IMU inputs of the flight (generic states; an exactly level hover
// with zero biases is a special point where even six sensors give rank 14).

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/estimation/observability.hpp"
#include "quadnav/io/error.hpp"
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

}  // namespace

void add_observe(CLI::App& app, const GlobalOptions&, Command& run) {
  struct Options {
    std::string filter{"full"}, ir{"X1,X2,Y1,Y2,Z1,Z2"}, scenario;
    bool all{false};
    double every_s{1.0};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("observe", "Observability rank and condition number along a flight");
  sub->add_option("--filter", opt->filter, "ahrs | full")->check(CLI::IsMember({"ahrs", "full"}));
  sub->add_option("--ir", opt->ir, "IR sensors of the full filter, e.g. X1,Y1,Z1");
  sub->add_flag("--all", opt->all, "The table of all 63 IR subsets");
  sub->add_option("--scenario", opt->scenario, "Scenario to fly (default: the built-in default flight)");
  sub->add_option("--every", opt->every_s, "Seconds between evaluated points of the flight")->check(CLI::PositiveNumber);
  sub->callback([opt, &run] {
    run = [opt] {
      const sim::Scenario s = opt->scenario.empty() ? sim::default_scenario() : sim::load_scenario(opt->scenario);
      const auto pts = sim::sample_flight(s, opt->every_s);
      estimation::FullSetup setup;
      setup.room = s.room;
      setup.gravity_m_s2 = s.vehicle.gravity_m_s2;
      setup.mag_inclination_rad = s.sensors.mag.inclination_rad;
      setup.mag_declination_rad = s.sensors.mag.declination_rad;
      for (int i = 0; i < 6; ++i) setup.ir_offsets_body_m[static_cast<std::size_t>(i)] = s.sensors.ir[static_cast<std::size_t>(i)].offset_body_m;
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
      return 0;
    };
  });
}

}  // namespace quadnav::app
