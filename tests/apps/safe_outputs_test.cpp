// Safe outputs (issue 7 item 5): an interrupted run leaves no whole-looking file and says what it
// wrote; input files are never modified.

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "cli_helpers.hpp"

namespace quadnav::testing {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const fs::path& p) {
  std::string out;
  FILE* f = std::fopen(p.c_str(), "rb");
  if (f == nullptr) return out;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  std::fclose(f);
  return out;
}

struct Stamp {
  std::string bytes;
  long long mtime_ns{0};
  long long size{0};
};

Stamp stamp(const fs::path& p) {
  struct stat st {};
  EXPECT_EQ(::stat(p.c_str(), &st), 0) << p;
  return {read_bytes(p), static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec,
          static_cast<long long>(st.st_size)};
}

bool has_temporary(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().find(".part") != std::string::npos) return true;
  }
  return false;
}

struct Interrupted {
  bool signalled{false};
  int signal{0};
  std::string stderr_text;
  bool saw_temporary{false};
};

// Starts `quadnav simulate scenario --out out`, waits until its first temporary exists (at most
// 10 s; then 0.3 s more so that it is inside the flight loop), sends `sig`, and collects. With
// `ignored`, quadnav starts with `sig` ignored (as under nohup): it must still be running 0.3 s
// after `sig`, and is then stopped with SIGTERM.
Interrupted interrupt_simulate(const fs::path& scenario, const fs::path& out, int sig, bool ignored = false,
                               bool* survived = nullptr) {
  int fds[2];
  Interrupted r;
  if (::pipe(fds) != 0) return r;
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Whatever the test runner was started with: each signal at its default, `sig` ignored if
    // asked; no core file from SIGQUIT.
    for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(s, SIG_DFL);
    if (ignored) std::signal(sig, SIG_IGN);
    const struct rlimit no_core {0, 0};
    ::setrlimit(RLIMIT_CORE, &no_core);
    ::dup2(fds[1], STDERR_FILENO);
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl(QUADNAV_EXE, QUADNAV_EXE, "--quiet", "simulate", scenario.c_str(), "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!has_temporary(out) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  r.saw_temporary = has_temporary(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, sig);
  if (ignored) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    int status = 0;
    if (survived != nullptr) *survived = ::waitpid(pid, &status, WNOHANG) == 0;
    ::kill(pid, SIGTERM);
  }
  char buf[4096];
  ssize_t n = 0;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) r.stderr_text.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.signalled = WIFSIGNALED(status);
  r.signal = r.signalled ? WTERMSIG(status) : 0;
  return r;
}

const char* kLong =
    "duration_s: 3600.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n";

void check_interrupted(int sig, const std::string& name) {
  const fs::path dir = fresh_dir(name);
  write_file(dir / "long.yaml", kLong);
  const fs::path out = dir / "out";
  const Interrupted r = interrupt_simulate(dir / "long.yaml", out, sig);
  ASSERT_TRUE(r.saw_temporary) << "simulate never started writing: " << r.stderr_text;
  EXPECT_TRUE(r.signalled) << r.stderr_text;
  EXPECT_EQ(r.signal, sig);
  // Nothing that looks whole, and no temporary left.
  for (const char* f : {"truth.csv", "commands.csv", "sensors.csv", "summary.json", "estimate.csv"}) {
    EXPECT_FALSE(fs::exists(out / f)) << f;
  }
  EXPECT_FALSE(has_temporary(out));
  EXPECT_NE(r.stderr_text.find("quadnav: interrupted by signal " + std::to_string(sig)), std::string::npos)
      << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("quadnav: completed: none"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("quadnav: not completed (removed): " + (out / "truth.csv").string()),
            std::string::npos)
      << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("quadnav: not completed (removed): " + (out / "sensors.csv").string()),
            std::string::npos)
      << r.stderr_text;
}

TEST(SafeOutputs, SigintDuringSimulateLeavesNoWholeLookingFile) { check_interrupted(SIGINT, "sigint"); }

TEST(SafeOutputs, SigtermDuringSimulateLeavesNoWholeLookingFile) { check_interrupted(SIGTERM, "sigterm"); }

// The terminal hanging up and quit (issue 14 item 5): their default action left the temporaries.
TEST(SafeOutputs, SighupDuringSimulateLeavesNoWholeLookingFile) { check_interrupted(SIGHUP, "sighup"); }

TEST(SafeOutputs, SigquitDuringSimulateLeavesNoWholeLookingFile) { check_interrupted(SIGQUIT, "sigquit"); }

TEST(SafeOutputs, AnIgnoredHangupStaysIgnored) {
  // Started under nohup, quadnav keeps flying through a hangup (and still cleans up on SIGTERM).
  const fs::path dir = fresh_dir("nohup");
  write_file(dir / "long.yaml", kLong);
  bool survived = false;
  const Interrupted r = interrupt_simulate(dir / "long.yaml", dir / "out", SIGHUP, true, &survived);
  ASSERT_TRUE(r.saw_temporary) << r.stderr_text;
  EXPECT_TRUE(survived) << r.stderr_text;
  EXPECT_EQ(r.signal, SIGTERM) << r.stderr_text;
  EXPECT_FALSE(has_temporary(dir / "out"));
  EXPECT_NE(r.stderr_text.find("quadnav: interrupted by signal " + std::to_string(SIGTERM)), std::string::npos)
      << r.stderr_text;
}

TEST(SafeOutputs, EstimateNeverModifiesItsInputs) {
  const fs::path dir = fresh_dir("inputs");
  write_file(dir / "s.yaml",
             "duration_s: 3.0\n"
             "trajectory:\n"
             "  waypoints:\n"
             "    - {t_s: 0.0, x_m: 2.0, y_m: 2.0, z_m: -1.0}\n");
  const CliResult sim = run_quadnav("--quiet simulate " + (dir / "s.yaml").string() + " --out " + (dir / "sim").string());
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const fs::path sensors = dir / "sim" / "sensors.csv";
  const fs::path truth = dir / "sim" / "truth.csv";
  const Stamp s0 = stamp(sensors);
  const Stamp t0 = stamp(truth);
  ASSERT_GT(s0.size, 1000);
  // Sleep past the file system's time resolution so that a rewrite would show in the mtime.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // Output into the input's own directory, the worst case for an accidental overwrite: it holds
  // simulate's summary.json, so estimate refuses (exit 2) and writes nothing.
  const fs::path summary = dir / "sim" / "summary.json";
  const Stamp m0 = stamp(summary);
  const std::string est_args =
      "--quiet estimate " + sensors.string() + " --reference " + truth.string() + " --out " + (dir / "sim").string();
  const CliResult refused = run_quadnav(est_args);
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("written by `quadnav simulate`"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "sim" / "estimate.csv"));
  const Stamp m1 = stamp(summary);
  EXPECT_EQ(m1.bytes, m0.bytes);
  EXPECT_EQ(m1.mtime_ns, m0.mtime_ns);
  // Without that summary, estimate writes beside its inputs and leaves them alone.
  fs::remove(summary);
  const CliResult est = run_quadnav(est_args);
  ASSERT_EQ(est.exit_code, 0) << est.output;
  EXPECT_TRUE(fs::exists(dir / "sim" / "estimate.csv"));
  const Stamp s1 = stamp(sensors);
  const Stamp t1 = stamp(truth);
  EXPECT_EQ(s1.bytes, s0.bytes);
  EXPECT_EQ(s1.mtime_ns, s0.mtime_ns);
  EXPECT_EQ(t1.bytes, t0.bytes);
  EXPECT_EQ(t1.mtime_ns, t0.mtime_ns);
  EXPECT_FALSE(has_temporary(dir / "sim"));
}

}  // namespace
}  // namespace quadnav::testing
