#pragma once
// One subcommand per job. Each registers its options on the CLI11 app and returns the function
// that runs it; the function returns the process exit code (0 ok, 2 bad input, 1 internal).

#include <functional>

#include <CLI/CLI.hpp>

namespace quadnav::app {

using Command = std::function<int()>;

struct GlobalOptions {
  bool quiet{false};
};

void add_simulate(CLI::App& app, const GlobalOptions& global, Command& run);
void add_estimate(CLI::App& app, const GlobalOptions& global, Command& run);
void add_observe(CLI::App& app, const GlobalOptions& global, Command& run);
void add_decode(CLI::App& app, const GlobalOptions& global, Command& run);
void add_calibrate(CLI::App& app, const GlobalOptions& global, Command& run);
void add_fit(CLI::App& app, const GlobalOptions& global, Command& run);
void add_sweep(CLI::App& app, const GlobalOptions& global, Command& run);
void add_merge(CLI::App& app, const GlobalOptions& global, Command& run);
void add_report(CLI::App& app, const GlobalOptions& global, Command& run);
void add_export(CLI::App& app, const GlobalOptions& global, Command& run);

/// Creates the output directory (and parents). Throws io::InputError if it cannot.
void make_output_dir(const std::string& dir);

}  // namespace quadnav::app
