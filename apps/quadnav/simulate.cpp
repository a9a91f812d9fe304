// quadnav simulate [SCENARIO.yaml] [--fly-on truth|estimate|onboard] --out DIR

#include <fmt/core.h>

#include <memory>
#include <vector>

#include "commands.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/hil/onboard_tour.hpp"
#include "quadnav/hil/raw_stream.hpp"
#include "quadnav/math/rotation.hpp"
#include "quadnav/math/time.hpp"
#include "quadnav/sim/estimator_source.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::app {

namespace {

struct SimulateOptions {
  std::string scenario;
  std::string out;
  std::string fly_on;  // empty: the scenario's fly_on
  bool strict{false};
};

// --fly-on onboard: the scenario's tour flown by the onboard code (hil::fly_onboard). The
// scenario's estimator, controller and telemetry keys are those of the host loops and are not used.
int fly_onboard(const SimulateOptions& opt, const GlobalOptions& global, const sim::Scenario& scenario) {
  const hil::OnboardFlightConfig config = [&] {
    try {
      hil::OnboardFlightConfig c = hil::onboard_flight_config(scenario);
      c.validate();
      return c;
    } catch (const std::invalid_argument& e) {
      throw io::InputError(scenario.source, 0, "--fly-on", e.what());
    }
  }();
  make_output_dir(opt.out);
  const hil::OnboardTourSummary s = hil::fly_onboard(scenario, config, opt.out);
  if (!global.quiet) {
    fmt::print("simulated '{}' ({}) on the flight computer: {:.1f} s, navigation at {:.2f} Hz ({} steps)\n",
               scenario.name, scenario.source, s.duration_s, s.nav_rate_hz, s.steps);
    fmt::print("tracking error: rms {:.3f} m, max {:.3f} m; final error {:.3f} m; closest to a wall {:.3f} m\n",
               s.tracking_rms_m, s.tracking_max_m, s.final_error_m, s.min_wall_distance_m);
    fmt::print("onboard estimate: position rmse {:.3f} m, attitude rmse {:.2f} deg (the error's whole angle), "
               "mean NEES {:.2f} (15 states)\n",
               s.position_rmse_m, math::rad_to_deg(s.attitude_rmse_rad), s.mean_nees);
    if (s.overruns > 0) fmt::print("navigation step overruns: {}\n", s.overruns);
    fmt::print("wall time {:.3f} s\n", s.wall_time_s);
    fmt::print("wrote {0}/truth.csv {0}/estimate.csv {0}/meta.yaml {0}/summary.json\n", opt.out);
  }
  if (s.min_wall_distance_m <= 0.0) {
    fmt::print(stderr, "quadnav: error: the vehicle left the room (closest to a wall {:.3f} m)\n", s.min_wall_distance_m);
    return 1;
  }
  return 0;
}

}  // namespace

void add_simulate(CLI::App& app, const GlobalOptions& global, Command& run) {
  using Options = SimulateOptions;
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Fly a scenario in closed loop; write truth.csv, commands.csv, sensors.csv, summary.json");
  sub->add_option("scenario", opt->scenario, "Scenario YAML (default: the built-in thesis flight of figures 4-8/4-9)");
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->add_option("--fly-on", opt->fly_on,
                  "What the controller flies on: the true state, the full filter run in the loop on the "
                  "simulated sensors (also writes estimate.csv), or 'onboard': the flight computer's own code "
                  "(navigation filter and position control, host build) from the sensors through the ADC model "
                  "(writes truth.csv, estimate.csv, meta.yaml, summary.json); overrides the scenario's fly_on")
      ->check(CLI::IsMember({"truth", "estimate", "onboard"}));
  sub->add_flag("--strict", opt->strict, "exit with code 3 when the in-loop estimate's verdict is invalid (--fly-on estimate)");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      // Load and check everything before anything is created on disk.
      check_summary_owner(opt->out, "simulate");
      sim::Scenario scenario = opt->scenario.empty() ? sim::default_scenario() : sim::load_scenario(opt->scenario);
      if (opt->fly_on == "onboard") return fly_onboard(*opt, global, scenario);
      if (!opt->fly_on.empty()) scenario.fly_on = opt->fly_on == "truth" ? sim::FlyOn::kTruth : sim::FlyOn::kEstimate;
      try {
        sim::validate(scenario);  // again: --fly-on chooses the loops that are flown
      } catch (const std::invalid_argument& e) {
        throw io::InputError(scenario.source, 0, opt->fly_on.empty() ? "" : "--fly-on", e.what());
      }
      make_output_dir(opt->out);
      // telemetry.raw_bin: the downlink stream is hil's, attached to the flight as a recorder.
      const std::unique_ptr<sim::FlightRecorder> raw_bin = hil::raw_bin_recorder(scenario, opt->out);
      std::vector<sim::FlightRecorder*> recorders;
      if (raw_bin) recorders.push_back(raw_bin.get());
      sim::FlightSummary s;
      try {
        s = sim::fly(scenario, opt->out, recorders);
      } catch (const sim::EstimatorDiverged& e) {
        fmt::print(stderr, "quadnav: error: {}\n", e.what());
        return 1;
      }
      const bool on_estimate = scenario.fly_on == sim::FlyOn::kEstimate;
      if (!global.quiet) {
        fmt::print("simulated '{}' ({}): {:.1f} s, {} truth rows, {} sensor rows\n", scenario.name, scenario.source,
                   s.duration_s, s.truth_rows, s.sensor_rows);
        fmt::print("tracking error: rms {:.3f} m, max {:.3f} m; final error {:.3f} m\n", s.tracking_rms_m,
                   s.tracking_max_m, s.final_error_m);
        if (on_estimate) {
          fmt::print("flown on the estimate (held {:.1f} s to initialise): estimation error rms {:.3f} m, {:.2f} deg\n",
                     math::to_seconds(s.hold_us), s.estimate_position_rmse_m,
                     math::rad_to_deg(s.estimate_attitude_rmse_rad));
          for (const auto& r : s.estimate_faults.resets) {
            fmt::print("divergence supervisor reset the filter at t = {:.3f} s ({})\n", r.t_s, r.reason);
          }
        }
        fmt::print("wall time {:.3f} s ({:.0f}x real time)\n", s.wall_time_s, s.real_time_factor);
        fmt::print("wrote {0}/truth.csv {0}/commands.csv {0}/sensors.csv {0}/meta.yaml {1}{0}/summary.json\n", opt->out,
                   on_estimate ? opt->out + "/estimate.csv " : std::string());
        if (s.estimate_verdict) fmt::print("{}\n", s.estimate_verdict->line());
      }
      if (opt->strict && s.estimate_verdict && s.estimate_verdict->verdict == estimation::Verdict::kInvalid) return 3;
      return 0;
    };
  });
}

}  // namespace quadnav::app
