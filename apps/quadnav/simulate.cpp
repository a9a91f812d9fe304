// quadnav simulate [SCENARIO.yaml] --out DIR

#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/sim/flight.hpp"
#include "quadnav/sim/scenario.hpp"

namespace quadnav::app {

void add_simulate(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string scenario;
    std::string out;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Fly a scenario in closed loop; write truth.csv, commands.csv, sensors.csv, summary.json");
  sub->add_option("scenario", opt->scenario, "Scenario YAML (default: the built-in thesis flight of figures 4-8/4-9)");
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      // Load and check everything before anything is created on disk.
      const sim::Scenario scenario = opt->scenario.empty() ? sim::default_scenario() : sim::load_scenario(opt->scenario);
      sim::validate(scenario);
      make_output_dir(opt->out);
      const sim::FlightSummary s = sim::fly(scenario, opt->out);
      if (!global.quiet) {
        fmt::print("simulated '{}' ({}): {:.1f} s, {} truth rows, {} sensor rows\n", scenario.name, scenario.source,
                   s.duration_s, s.truth_rows, s.sensor_rows);
        fmt::print("tracking error: rms {:.3f} m, max {:.3f} m; final error {:.3f} m\n", s.tracking_rms_m,
                   s.tracking_max_m, s.final_error_m);
        fmt::print("wall time {:.3f} s ({:.0f}x real time)\n", s.wall_time_s, s.real_time_factor);
        fmt::print("wrote {0}/truth.csv {0}/commands.csv {0}/sensors.csv {0}/summary.json\n", opt->out);
      }
      return 0;
    };
  });
}

}  // namespace quadnav::app
