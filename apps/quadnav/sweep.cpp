// quadnav sweep CONFIG.yaml --out DIR [--threads N] [--shard i/n] [--no-plot]
// quadnav merge --out DIR SHARD...   (or: quadnav merge DIR SHARD...)
// Monte Carlo over IR sensor sets (issue 6 item 2): every set x N seeded runs of one flight, the
// full filter per set. A whole sweep writes DIR/sweep.csv, runs.csv, summary.json and
// sweep.png (tools/plot_sweep.py, if /usr/bin/python3 has matplotlib); with --shard it writes
// DIR/shard-i-of-n.txt instead, and `quadnav merge` joins such files into the same outputs,
// byte for byte. docs/scaling.md shows GNU parallel and Slurm use.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "data_files.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/sweep/sweep.hpp"

namespace quadnav::app {
namespace {

std::string format_duration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const auto t = static_cast<long long>(s + 0.5);
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, static_cast<int>((t / 60) % 60));
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, static_cast<int>(t % 60));
  return fmt::format("{}s", t);
}

// Progress on stderr: done/total, rate, ETA. On a terminal one line redrawn at most 5 times a
// second; otherwise (a batch job's log, e.g. Slurm's) a line of its own every 30 s and at the end,
// so that a log shows how far a run got without a redraw character per update.
class Progress {
 public:
  enum class Mode { kOff, kTerminal, kLines };
  explicit Progress(Mode mode) : mode_(mode), start_(Clock::now()), last_(start_) {}
  void update(std::size_t done, std::size_t total) {
    if (mode_ == Mode::kOff) return;
    const auto now = Clock::now();
    const auto every = mode_ == Mode::kTerminal ? std::chrono::milliseconds(200) : std::chrono::milliseconds(30'000);
    if (done != total && now - last_ < every) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total - done) / rate : -1.0;
    std::fprintf(stderr, "%ssweep: %zu/%zu runs (%.0f %%), %.1f runs/s, ETA %s%s", mode_ == Mode::kTerminal ? "\r" : "",
                 done, total, total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0, rate,
                 format_duration(eta).c_str(), mode_ == Mode::kTerminal && done != total ? "   " : "\n");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  Mode mode_;
  Clock::time_point start_, last_;
};

// Worker threads beyond this are refused: a typo (1000 for 100), not a machine.
constexpr unsigned kMaxThreads = 1024;

// The figure, if /usr/bin/python3 with matplotlib is there; otherwise says it skipped.
// tools/plot_sweep.py: under QUADNAV_TOOLS_DIR, installed beside the program, or in the source tree.
void plot(const std::string& dir, bool quiet) {
  const DataDir tools = find_tools_dir({"plot_sweep.py", "atomic_file.py"});
  const bool have_python = run_child({"/usr/bin/python3", "-c", "import matplotlib"}, true, true) == 0;
  if (!have_python || tools.dir.empty()) {
    if (!quiet) {
      fmt::print("skipped the figure: {}\n", have_python ? "plot_sweep.py not found in " + tools.tried_text()
                                                         : "/usr/bin/python3 with matplotlib not found");
    }
    return;
  }
  const std::string script = (tools.dir / "plot_sweep.py").string();
  if (run_child({"/usr/bin/python3", "-B", script, dir + "/sweep.csv", dir + "/sweep.png"}, true) != 0) {
    fmt::print(stderr, "quadnav: warning: {} failed; the CSV files are complete\n", script);
  } else if (!quiet) {
    fmt::print("wrote {}/sweep.png\n", dir);
  }
}

void print_table(const sweep::SweepTable& t, bool quiet, const std::string& dir) {
  if (quiet) return;
  const auto sums = t.summaries();
  fmt::print("{:<20s} {:>4s} {:>9s} {:>11s} {:>10s} {:>9s} {:>8s}\n", "IR set", "rank", "condition", "pos med [m]",
             "att [deg]", "mean NEES", "diverged");
  for (const auto& s : sums) {
    fmt::print("{:<20s} {:>4d} {:>9.2g} {:>11.3f} {:>10.2f} {:>9.1f} {:>8d}\n", s.name, s.observability.rank_max,
               s.observability.condition_median, s.position_median_m, s.attitude_median_rad * 57.29577951308232,
               s.mean_nees, s.diverged);
  }
  fmt::print("wrote {0}/sweep.csv {0}/runs.csv {0}/summary.json\n", dir);
}

}  // namespace

void add_sweep(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string config, out, shard;
    unsigned threads{0};
    bool no_plot{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("sweep", "Monte Carlo over IR sensor sets: N seeded runs of one flight per set");
  sub->add_option("config", opt->config, "sweep config YAML (configs/sweep.yaml)")->required();
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->add_option("--threads", opt->threads,
                  fmt::format("Worker threads, 1 ... {} (default: all cores; never more than the runs to do)", kMaxThreads))
      ->check(CLI::Range(1u, kMaxThreads));
  sub->add_option("--shard", opt->shard, "Run only slice i of n (0-based), writing DIR/shard-i-of-n.txt for `quadnav merge`");
  sub->add_flag("--no-plot", opt->no_plot, "Do not draw sweep.png");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      const bool quiet = global.quiet;  // -q / --quiet, before or after the subcommand
      if (opt->shard.empty()) check_summary_owner(opt->out, "sweep");
      const sweep::SweepConfig cfg = sweep::load_sweep_config(opt->config);
      sweep::RunOptions ro;
      ro.threads = opt->threads;
      if (!opt->shard.empty()) ro.shard = sweep::parse_shard(opt->shard);
      make_output_dir(opt->out);
      const sweep::ItemRange range = sweep::shard_range(sweep::item_count(cfg), ro.shard);
      const std::size_t items = range.end - range.first;
      unsigned threads = ro.threads ? ro.threads : std::max(1u, std::thread::hardware_concurrency());
      if (items > 0 && threads > items) {
        if (!quiet && ro.threads) fmt::print("sweep: --threads {} for {} runs: {} threads\n", ro.threads, items, items);
        threads = static_cast<unsigned>(items);
      }
      ro.threads = threads;
      if (!quiet) {
        fmt::print("sweep over '{}' ({}): {} sets x {} runs, items {}..{} of {}, {} threads, config hash {}\n",
                   cfg.scenario.name, cfg.scenario.source, cfg.sets.size(), cfg.runs, range.first, range.end,
                   sweep::item_count(cfg), threads, cfg.config_hash);
      }
      auto progress = std::make_shared<Progress>(quiet                      ? Progress::Mode::kOff
                                                 : ::isatty(STDERR_FILENO) ? Progress::Mode::kTerminal
                                                                           : Progress::Mode::kLines);
      ro.progress = [progress](std::size_t done, std::size_t total) { progress->update(done, total); };
      const auto t0 = std::chrono::steady_clock::now();
      sweep::ShardResult result = sweep::run_sweep(cfg, ro);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::size_t n = result.runs.size();
      if (!opt->shard.empty()) {
        const std::string file = fmt::format("{}/shard-{}-of-{}.txt", opt->out, ro.shard.index, ro.shard.count);
        sweep::write_shard(result, file);
        if (!quiet) fmt::print("{} runs in {:.1f} s ({:.2f} runs/s); wrote {}\n", n, wall, static_cast<double>(n) / wall, file);
        return 0;
      }
      const sweep::SweepTable table = sweep::table_from(std::move(result));
      sweep::write_sweep_outputs(table, opt->out);
      if (!quiet) fmt::print("{} runs in {:.1f} s ({:.2f} runs/s)\n", n, wall, static_cast<double>(n) / wall);
      print_table(table, quiet, opt->out);
      if (!opt->no_plot) plot(opt->out, quiet);
      return 0;
    };
  });
}

void add_merge(CLI::App& app, const GlobalOptions& global, Command& run) {
  struct Options {
    std::string out;
    std::vector<std::string> shards;
    bool no_plot{false};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("merge", "Join the shard files of `quadnav sweep --shard` into sweep.csv");
  sub->add_option("--out", opt->out, "Output directory (without --out: the first positional argument)");
  sub->add_option("shards", opt->shards, "Shard files, or directories holding shard-*-of-*.txt files")->required();
  sub->add_flag("--no-plot", opt->no_plot, "Do not draw sweep.png");
  sub->callback([opt, &global, &run] {
    run = [opt, &global] {
      if (opt->out.empty()) {  // `quadnav merge OUT SHARD_DIR...`
        if (opt->shards.size() < 2) throw io::InputError("", 0, "--out", "give --out DIR or OUT SHARD...");
        opt->out = opt->shards.front();
        opt->shards.erase(opt->shards.begin());
      }
      check_summary_owner(opt->out, "sweep");  // merge writes the sweep's summary.json
      std::vector<std::string> files;
      for (const auto& s : opt->shards) {
        if (std::filesystem::is_directory(s)) {
          std::vector<std::string> in_dir;
          for (const auto& e : std::filesystem::directory_iterator(s)) {
            const std::string name = e.path().filename().string();
            if (e.is_regular_file() && name.rfind("shard-", 0) == 0 && e.path().extension() == ".txt") {
              in_dir.push_back(e.path().string());
            }
          }
          std::sort(in_dir.begin(), in_dir.end());
          if (in_dir.empty()) throw io::InputError(s, 0, "SHARD", "no shard-*-of-*.txt file in the directory");
          files.insert(files.end(), in_dir.begin(), in_dir.end());
        } else {
          files.push_back(s);
        }
      }
      std::vector<sweep::ShardResult> shards;
      for (const auto& f : files) shards.push_back(sweep::read_shard(f));
      const sweep::SweepTable table = sweep::merge_shards(std::move(shards), files);
      make_output_dir(opt->out);
      sweep::write_sweep_outputs(table, opt->out);
      if (!global.quiet) fmt::print("merged {} shard files, {} runs\n", files.size(), table.runs.size());
      print_table(table, global.quiet, opt->out);
      if (!opt->no_plot) plot(opt->out, global.quiet);
      return 0;
    };
  });
}

}  // namespace quadnav::app
