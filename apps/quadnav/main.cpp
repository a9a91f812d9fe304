// quadnav: the command-line program. `quadnav <subcommand> [options]`, `--help` on each.
// Exit codes: 0 success, 2 bad input (io::InputError: the message names file, key and line),
// 1 internal failure (a failed QUADNAV_DEMAND or any other exception: a bug, not the input).
// docs/reliability.md, "Input errors".

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <new>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "commands.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/io/output.hpp"

extern char** environ;

namespace {

// The child run_child waits for (0: none).
volatile std::sig_atomic_t g_child_pid = 0;

// The signals that end quadnav with its partial outputs removed: interrupt, terminate, the
// terminal hanging up and quit (their default action would leave the temporaries behind).
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

extern "C" void on_signal(int sig) {
  // A child (tools/report.py, plot_sweep.py) gets the signal too and is waited for, so that it
  // removes its own temporaries first (kill and waitpid are async-signal-safe).
  if (const pid_t child = static_cast<pid_t>(g_child_pid); child > 0) {
    ::kill(child, sig);
    while (::waitpid(child, nullptr, 0) < 0 && errno == EINTR) {
    }
  }
  // Leave no whole-looking partial output behind (design "Conventions") and say what was
  // written; async-signal-safe (unlink and write only).
  quadnav::io::interrupt_cleanup(sig, STDERR_FILENO);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

namespace quadnav::app {

std::optional<std::string> path_in_summary(const std::string& summary_json, const std::string& key) {
  std::ifstream in(summary_json);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::regex re("\"" + key + R"re("\s*:\s*"((?:[^"\\]|\\.)*)")re");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nullopt;
  return m[1].str();
}

std::string summary_writer(const std::string& summary_json) {
  std::ifstream in(summary_json);
  if (!in) return {};
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  // The first key of each command's summary (replay, sim and sweep write them in this order).
  std::smatch m;
  if (!std::regex_search(head, m, std::regex(R"re(^\s*\{\s*"([^"]*)")re"))) return "another program";
  if (m[1] == "filter") return "estimate";
  if (m[1] == "scenario") return "simulate";
  if (m[1] == "config_hash") return "sweep";
  if (m[1] == "sensed_along") return "sense";
  return "another program";
}

void check_summary_owner(const std::string& dir, const std::string& command) {
  const std::string path = (std::filesystem::path(dir) / "summary.json").string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return;
  const std::string writer = summary_writer(path);
  if (writer == command) return;
  const std::string who = writer == "another program" ? writer : "`quadnav " + writer + "`";
  throw io::InputError(path, 0, "--out",
                       fmt::format("written by {}; `quadnav {}` would overwrite it: give another --out (e.g. {})", who,
                                   command, (std::filesystem::path(dir) / command).string()));
}

void make_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw io::InputError(dir, 0, "--out", "cannot create the output directory: " + ec.message());
  }
}

int run_child(const std::vector<std::string>& args, bool quiet_stdout, bool quiet_stderr) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  ::posix_spawn_file_actions_init(&actions);
  if (quiet_stdout) ::posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  if (quiet_stdout && quiet_stderr) ::posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  // Block the signals around the spawn so the handler never sees a pid that is not stored yet.
  sigset_t block, old;
  sigemptyset(&block);
  for (const int sig : kCleanupSignals) sigaddset(&block, sig);
  ::sigprocmask(SIG_BLOCK, &block, &old);
  // The child must not inherit that block (it would never see the forwarded signal).
  posix_spawnattr_t attr;
  ::posix_spawnattr_init(&attr);
  ::posix_spawnattr_setsigmask(&attr, &old);
  ::posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = 0;
  const int err = ::posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), environ);
  if (err == 0) g_child_pid = static_cast<std::sig_atomic_t>(pid);
  ::sigprocmask(SIG_SETMASK, &old, nullptr);
  ::posix_spawnattr_destroy(&attr);
  ::posix_spawn_file_actions_destroy(&actions);
  if (err != 0) throw std::runtime_error(fmt::format("cannot run {}: {}", args[0], std::strerror(err)));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      g_child_pid = 0;
      throw std::runtime_error(fmt::format("waiting for {}: {}", args[0], std::strerror(errno)));
    }
  }
  g_child_pid = 0;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace quadnav::app

int main(int argc, char** argv) {
  for (const int sig : kCleanupSignals) {
    // A signal ignored by whoever started us stays ignored (nohup; a shell's background job).
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    std::signal(sig, on_signal);
  }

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
  quadnav::app::add_sense(app, global, run);
  quadnav::app::add_view(app, global, run);
  quadnav::app::add_import(app, global, run);
  quadnav::app::add_version(app, run);
  // -q / --quiet after the subcommand as well as before it: the same flag.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->add_flag("-q,--quiet", global.quiet, "Print nothing but errors (also before the subcommand)");
  }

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
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "quadnav: internal error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    // Not an InputError: whatever the input was, quadnav should have named it at the edge. A
    // library's argument check (std::invalid_argument) that fires here is such a missed edge check.
    fmt::print(stderr, "quadnav: internal error: {}\n", e.what());
    return 1;
  }
}
