#pragma once
// One subcommand per job. Each registers its options on the CLI11 app and returns the function
// that runs it; the function returns the process exit code (0 ok, 2 bad input, 1 internal).

#include <functional>
#include <optional>
#include <string>
#include <vector>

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
void add_sense(CLI::App& app, const GlobalOptions& global, Command& run);
void add_view(CLI::App& app, const GlobalOptions& global, Command& run);
void add_import(CLI::App& app, const GlobalOptions& global, Command& run);
/// --version, and the `version` subcommand (version.cpp).
void add_version(CLI::App& app, Command& run);

/// The string a summary.json holds under `key` (e.g. "sensors": the log an estimate ran on), if any.
std::optional<std::string> path_in_summary(const std::string& summary_json, const std::string& key);

/// The quadnav command that wrote a summary.json ("estimate", "simulate", "sweep"), "another
/// program" if it is none of theirs, "" if there is no such file.
std::string summary_writer(const std::string& summary_json);

/// Throws io::InputError if `dir` holds a summary.json that another command than `command` wrote
/// (a run's summary is never overwritten by another kind of run; the same command may rerun).
void check_summary_owner(const std::string& dir, const std::string& command);

/// Creates the output directory (and parents). Throws io::InputError if it cannot.
void make_output_dir(const std::string& dir);

/// Runs args[0] with args (no shell, so paths need no quoting; stdout, and with `quiet_stderr`
/// stderr too, to /dev/null if `quiet_stdout`) and waits for it. While it runs, a SIGINT/SIGTERM/SIGHUP/SIGQUIT to quadnav is forwarded to it
/// and quadnav waits for it to clean up before it dies itself. Returns its exit code, or -1 if it
/// did not exit normally; throws std::runtime_error if it cannot be started.
int run_child(const std::vector<std::string>& args, bool quiet_stdout = false, bool quiet_stderr = false);

}  // namespace quadnav::app
