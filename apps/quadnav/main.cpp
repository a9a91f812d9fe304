// quadnav: the command-line program. `quadnav <subcommand> [options]`, `--help` on each.
// Exit codes: 0 success, 2 bad input (the message names file, key and line), 1 internal failure.

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"

namespace {

extern "C" void on_signal(int sig) {
  // Leave no whole-looking partial output behind (design "Conventions") and say what was
  // written; async-signal-safe (unlink and write only).
  quadnav::io::interrupt_cleanup(sig, STDERR_FILENO);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

namespace quadnav::app {

void make_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw io::InputError(dir, 0, "--out", "cannot create the output directory: " + ec.message());
  }
}

}  // namespace quadnav::app

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  CLI::App app{"quadnav: indoor navigation and control of a small quadrotor (Wierema 2008)"};
  app.require_subcommand(1);
  quadnav::app::GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print nothing but errors");
  quadnav::app::Command run;
  quadnav::app::add_simulate(app, global, run);
  quadnav::app::add_estimate(app, global, run);
  quadnav::app::add_observe(app, global, run);
  quadnav::app::add_decode(app, global, run);
  quadnav::app::add_calibrate(app, global, run);
  quadnav::app::add_fit(app, global, run);
  quadnav::app::add_sweep(app, global, run);
  quadnav::app::add_merge(app, global, run);
  quadnav::app::add_report(app, global, run);
  quadnav::app::add_export(app, global, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return run();
  } catch (const quadnav::io::InputError& e) {
    fmt::print(stderr, "quadnav: error: {}\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "quadnav: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "quadnav: internal error: {}\n", e.what());
    return 1;
  }
}
