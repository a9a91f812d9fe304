// The sensor-set sweep (issue 6 items 2, 5): results depend only on (config, run index), not on
// threads or shards; merge checks coverage; config errors name file, key and line.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../apps/cli_helpers.hpp"
#include "quadnav/io/error.hpp"
#include "quadnav/sweep/sweep.hpp"

namespace quadnav::sweep {
namespace {

namespace fs = std::filesystem;
using quadnav::testing::fresh_dir;
using quadnav::testing::run_quadnav;
using quadnav::testing::write_file;

const char* kShortFlight =
    "duration_s: 6.0\n"
    "trajectory:\n"
    "  waypoints:\n"
    "    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -0.3}\n"
    "    - {t_s: 3.0, x_m: 2.0, y_m: 2.2, z_m: -1.2}\n"
    "    - {t_s: 6.0, x_m: 2.4, y_m: 1.8, z_m: -1.4, psi_deg: 15}\n";

const char* kSmallSweep =
    "scenario: flight.yaml\n"
    "ir_sets: [X1-X2-Y1-Y2-Z1-Z2, X1-Y1-Z1, X1-X2-Y1-Z1, Z2]\n"
    "runs: 3\n"
    "base_seed: 7\n"
    "score_after_s: 1.0\n";

// A directory with the short flight and the small sweep config.
fs::path small_setup(const std::string& name) {
  const fs::path d = fresh_dir("sweep_" + name);
  write_file(d / "flight.yaml", kShortFlight);
  write_file(d / "sweep.yaml", kSmallSweep);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SweepConfig, KeysAreReadAndDefaultsAreTheFull63) {
  const fs::path d = small_setup("keys");
  const SweepConfig c = load_sweep_config((d / "sweep.yaml").string());
  EXPECT_EQ(c.sets.size(), 4u);
  EXPECT_EQ(c.sets[1], estimation::parse_ir_mask("X1-Y1-Z1"));
  EXPECT_EQ(c.runs, 3u);
  EXPECT_EQ(c.base_seed, 7u);
  EXPECT_DOUBLE_EQ(c.score_after_s, 1.0);
  EXPECT_DOUBLE_EQ(c.estimate.score_after_s, 1.0);
  EXPECT_DOUBLE_EQ(c.scenario.duration_s, 6.0);
  EXPECT_EQ(item_count(c), 12u);

  const SweepConfig def = load_sweep_config_string("{}", "empty.yaml", "");
  EXPECT_EQ(def.sets.size(), 63u);
  for (std::size_t i = 0; i < 63; ++i) EXPECT_EQ(def.sets[i], i + 1);
  EXPECT_EQ(def.runs, 20u);
  EXPECT_DOUBLE_EQ(def.scenario.duration_s, 60.0);
  // The hash follows the bytes of the files that decide the results.
  EXPECT_NE(def.config_hash, c.config_hash);
  EXPECT_EQ(load_sweep_config_string("{}", "other-name.yaml", "").config_hash, def.config_hash);
  EXPECT_NE(load_sweep_config_string("runs: 20\n", "x.yaml", "").config_hash, def.config_hash);
}

struct BadCase {
  const char* name;
  std::string yaml;
  std::string key;  // must appear in the message
  int line;         // "file:line" must appear (0: no line check)
};
// gtest prints the case by its name (not as raw bytes) in failure messages.
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class SweepConfigErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(SweepConfigErrors, NameFileKeyAndLine) {
  const BadCase& bc = GetParam();
  const fs::path d = small_setup(std::string("bad_") + bc.name);
  write_file(d / "bad.yaml", bc.yaml);
  const std::string file = (d / "bad.yaml").string();
  try {
    (void)load_sweep_config(file);
    FAIL() << "no error for " << bc.name;
  } catch (const io::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(bc.key), std::string::npos) << msg;
    if (bc.line > 0) {
      EXPECT_NE(msg.find(file + ":" + std::to_string(bc.line)), std::string::npos) << msg;
    }
    EXPECT_EQ(e.file(), file) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SweepConfigErrors,
    ::testing::Values(BadCase{"unknown_key", "runs: 3\nrunz: 4\n", "runz", 2},
                      BadCase{"bad_set", "runs: 3\nir_sets:\n  - X1-Y1-Z1\n  - X1-Q7\n", "ir_sets[1]", 4},
                      BadCase{"duplicate_set", "ir_sets: [X1-Y1-Z1, Z1-Y1-X1]\n", "ir_sets[1]", 1},
                      BadCase{"not_all", "\nir_sets: some\n", "ir_sets", 2},
                      BadCase{"empty_list", "ir_sets: []\n", "ir_sets", 1},
                      // [X1,Y1,Z1] is --ir X1,Y1,Z1's one set, not three: ambiguous, refused.
                      BadCase{"flat_single_names", "runs: 2\nir_sets: [X1,Y1,Z1]\n", "reads as 3 sets of one sensor", 2},
                      BadCase{"nested_bad_name", "ir_sets: [[X1, Q7]]\n", "ir_sets[0]", 1},
                      BadCase{"zero_runs", "base_seed: 1\nruns: 0\n", "runs", 2},
                      BadCase{"negative_seed", "base_seed: -1\n", "base_seed", 1},
                      BadCase{"score_after_flight", "scenario: flight.yaml\nscore_after_s: 7.0\n", "score_after_s", 2},
                      BadCase{"missing_scenario", "\n\nscenario: nowhere.yaml\n", "scenario", 3},
                      BadCase{"missing_estimator", "estimator: nowhere.yaml\n", "estimator", 1},
                      BadCase{"observability_period", "observability_every_s: 0\n", "observability_every_s", 1}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

TEST(SweepConfig, ASetIsWrittenAsTheIrOptionWritesItOrAsAListOfNames) {
  const fs::path d = small_setup("set_syntax");
  write_file(d / "s.yaml", "ir_sets: ['X1,Y1,Z1', X1-X2-Z1, [Y1, Z2], [Z1]]\n");
  const SweepConfig c = load_sweep_config((d / "s.yaml").string());
  ASSERT_EQ(c.sets.size(), 4u);
  EXPECT_EQ(c.sets[0], estimation::parse_ir_mask("X1,Y1,Z1"));
  EXPECT_EQ(c.sets[1], estimation::parse_ir_mask("X1,X2,Z1"));
  EXPECT_EQ(c.sets[2], estimation::parse_ir_mask("Y1,Z2"));
  EXPECT_EQ(c.sets[3], estimation::parse_ir_mask("Z1"));
}

TEST(SweepConfig, ErrorsInsideTheEstimatorFileNameThatFile) {
  const fs::path d = small_setup("estimator_error");
  write_file(d / "est.yaml", "full:\n  gyro_noise_var: [0.005, 0.002]\n");
  write_file(d / "s.yaml", "estimator: est.yaml\n");
  try {
    (void)load_sweep_config((d / "s.yaml").string());
    FAIL();
  } catch (const io::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find((d / "est.yaml").string() + ":2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("full.gyro_noise_var"), std::string::npos) << msg;
  }
}

// The central property: sweep.csv (and runs.csv, summary.json) byte for byte the same with 1 and
// 2 threads and as 2 (or 3) shards merged.
TEST(Sweep, IdenticalOutputWithOneAndTwoThreadsAndMergedShards) {
  const fs::path d = small_setup("identical");
  const SweepConfig c = load_sweep_config((d / "sweep.yaml").string());

  RunOptions one;
  one.threads = 1;
  const SweepTable t1 = table_from(run_sweep(c, one));
  fs::create_directories(d / "t1");
  write_sweep_outputs(t1, (d / "t1").string());

  RunOptions two;
  two.threads = 2;
  std::size_t calls = 0, last_done = 0;
  two.progress = [&](std::size_t done, std::size_t total) {
    ++calls;
    EXPECT_EQ(total, 12u);
    EXPECT_EQ(done, last_done + 1);  // serialised, counted once each
    last_done = done;
  };
  fs::create_directories(d / "t2");
  write_sweep_outputs(table_from(run_sweep(c, two)), (d / "t2").string());
  EXPECT_EQ(calls, 12u);

  for (const std::size_t n : {2u, 3u}) {
    std::vector<ShardResult> shards;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < n; ++i) {
      RunOptions o;
      o.threads = 2;
      o.shard = {i, n};
      const std::string file = (d / ("shard-" + std::to_string(i) + "-of-" + std::to_string(n) + ".txt")).string();
      write_shard(run_sweep(c, o), file);
      shards.push_back(read_shard(file));  // through the file, as `quadnav merge` does
      names.push_back(file);
    }
    const fs::path out = d / ("merged" + std::to_string(n));
    fs::create_directories(out);
    write_sweep_outputs(merge_shards(shards, names), out.string());
    for (const char* f : {"sweep.csv", "runs.csv", "summary.json"}) {
      EXPECT_EQ(slurp(out / f), slurp(d / "t1" / f)) << f << " with " << n << " shards";
    }
  }
  for (const char* f : {"sweep.csv", "runs.csv", "summary.json"}) {
    EXPECT_EQ(slurp(d / "t2" / f), slurp(d / "t1" / f)) << f;
  }

  // Not trivially equal: 4 sets + header, distinct results per set and per run.
  const std::string csv = slurp(d / "t1" / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  const auto sums = t1.summaries();
  ASSERT_EQ(sums.size(), 4u);
  EXPECT_NE(sums[0].position_median_m, sums[1].position_median_m);
  EXPECT_NE(t1.runs[0].position_rmse_m, t1.runs[4].position_rmse_m);  // set 0, runs 0 and 1
  // Z2 alone leaves x and y unobserved: its runs' position is invalid (never measured), so the
  // sweep counts them as diverged (runs.csv keeps their numbers, far worse than all six).
  EXPECT_EQ(sums[3].diverged, 3u);
  EXPECT_GT(t1.runs[3].position_rmse_m, 5.0 * sums[0].position_median_m);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& s = sums[i];
    EXPECT_EQ(s.runs, 3u);
    EXPECT_EQ(s.diverged, 0u) << s.name;
    EXPECT_EQ(s.nees_dof, 15);
    EXPECT_LT(s.nees_bounds.lower, 15.0);
    EXPECT_GT(s.nees_bounds.upper, 15.0);
  }
}

// Common random numbers: run r has the same seed (and flight) for every set, and an item's result
// is reproduced by running that item alone.
TEST(Sweep, RunsDependOnlyOnConfigAndRunIndex) {
  const fs::path d = small_setup("crn");
  const SweepConfig c = load_sweep_config((d / "sweep.yaml").string());
  RunOptions o;
  o.threads = 2;
  const SweepTable t = table_from(run_sweep(c, o));
  ASSERT_EQ(t.runs.size(), 12u);
  std::set<std::uint64_t> seeds;
  for (const auto& r : t.runs) {
    EXPECT_EQ(r.seed, run_seed(7, r.run));
    EXPECT_EQ(r.seed, t.runs[r.run * 4].seed);
    seeds.insert(r.seed);
  }
  EXPECT_EQ(seeds.size(), 3u);
  EXPECT_NE(run_seed(7, 1), run_seed(8, 0));  // neighbouring base seeds share no run
  const RunResult alone = run_one(c, t.runs[6].mask, t.runs[6].run);  // item 6 = run 1, X1-X2-Y1-Z1
  EXPECT_EQ(alone.mask, estimation::parse_ir_mask("X1-X2-Y1-Z1"));
  EXPECT_EQ(alone.position_rmse_m, t.runs[6].position_rmse_m);
  EXPECT_EQ(alone.mean_nees, t.runs[6].mean_nees);
  EXPECT_EQ(alone.acc_bias_rmse_m_s2, t.runs[6].acc_bias_rmse_m_s2);
}

TEST(Sweep, ShardRangesCoverEveryItemOnce) {
  for (const std::size_t total : {1u, 12u, 1260u, 1261u}) {
    for (const std::size_t n : {1u, 2u, 3u, 7u, 64u}) {
      std::size_t next = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const ItemRange r = shard_range(total, {i, n});
        EXPECT_EQ(r.first, next);
        EXPECT_LE(r.end - r.first, total / n + 1);
        next = r.end;
      }
      EXPECT_EQ(next, total);
    }
  }
  EXPECT_EQ(parse_shard("2/5").index, 2u);
  EXPECT_EQ(parse_shard("2/5").count, 5u);
  for (const char* bad : {"5/5", "1/0", "1", "a/2", "1/2/3", "-1/2", ""}) {
    EXPECT_THROW((void)parse_shard(bad), io::InputError) << bad;
  }
}

TEST(Merge, RejectsOverlappingMissingAndForeignShards) {
  const fs::path d = small_setup("merge_lib");
  const SweepConfig c = load_sweep_config((d / "sweep.yaml").string());
  auto shard = [&](std::size_t i, std::size_t n) {
    RunOptions o;
    o.threads = 2;
    o.shard = {i, n};
    return run_sweep(c, o);
  };
  const ShardResult a = shard(0, 2), b = shard(1, 2), c3 = shard(1, 3);
  EXPECT_NO_THROW((void)merge_shards({a, b}, {"a", "b"}));
  EXPECT_NO_THROW((void)merge_shards({b, a}, {"b", "a"}));
  auto message = [](std::vector<ShardResult> s, std::vector<std::string> n) {
    try {
      (void)merge_shards(std::move(s), n);
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({a}, {"a"}).find("in no shard"), std::string::npos);
  EXPECT_NE(message({a, b, c3}, {"a", "b", "c3"}).find("overlapping"), std::string::npos);
  EXPECT_NE(message({a, a, b}, {"a", "a2", "b"}).find("overlapping"), std::string::npos);
  ShardResult foreign = b;
  foreign.meta.config_hash = "0123456789abcdef";
  EXPECT_NE(message({a, foreign}, {"a", "foreign"}).find("another config"), std::string::npos);
  ShardResult relabelled = b;
  relabelled.runs[0].run += 1;
  EXPECT_NE(message({a, relabelled}, {"a", "r"}).find("another set or run"), std::string::npos);
}

TEST(Merge, ShardFilesRoundTripAndTruncationIsAnError) {
  const fs::path d = small_setup("shard_file");
  const SweepConfig c = load_sweep_config((d / "sweep.yaml").string());
  RunOptions o;
  o.shard = {1, 2};
  o.threads = 2;
  const ShardResult s = run_sweep(c, o);
  const std::string file = (d / "s.txt").string();
  write_shard(s, file);
  const ShardResult back = read_shard(file);
  ASSERT_EQ(back.runs.size(), s.runs.size());
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    EXPECT_EQ(back.runs[i].item, s.runs[i].item);
    EXPECT_EQ(back.runs[i].seed, s.runs[i].seed);
    EXPECT_EQ(back.runs[i].position_rmse_m, s.runs[i].position_rmse_m);  // exact round trip
    EXPECT_EQ(back.runs[i].mean_nees, s.runs[i].mean_nees);
  }
  ASSERT_EQ(back.observability.size(), 4u);
  EXPECT_EQ(back.observability[1].condition_median, s.observability[1].condition_median);
  EXPECT_TRUE(std::isinf(back.observability[3].condition_median));  // Z2 alone: sigma_min = 0
  const std::string text = slurp(file);
  write_file(d / "cut.txt", text.substr(0, text.size() - 10));
  EXPECT_THROW((void)read_shard((d / "cut.txt").string()), io::InputError);
  write_file(d / "junk.txt", "hello\n");
  EXPECT_THROW((void)read_shard((d / "junk.txt").string()), io::InputError);
}

// A filter that blows up is a counted divergence, not a crash: an absurd gyro noise makes the
// covariance overflow, which the engine's finite checks turn into an exception.
TEST(Sweep, DivergedRunsAreCountedNotFatal) {
  const fs::path d = small_setup("diverge");
  // A 1e300 variance overflows the filter; as a file it is an input error now (the variances'
  // range is [0, 1e6], docs/configuration.md "Limits"), so the tuning is set in code.
  write_file(d / "est.yaml", "full:\n  gyro_noise_var: [1e300, 1e300, 1e300]\n");
  write_file(d / "s.yaml", "scenario: flight.yaml\nestimator: est.yaml\nir_sets: [X1-Y1-Z1]\nruns: 2\nscore_after_s: 1\n");
  EXPECT_THROW(load_sweep_config((d / "s.yaml").string()), io::InputError);
  write_file(d / "s.yaml", "scenario: flight.yaml\nir_sets: [X1-Y1-Z1]\nruns: 2\nscore_after_s: 1\n");
  SweepConfig c = load_sweep_config((d / "s.yaml").string());
  c.estimate.full_tuning.gyro_noise_var = Eigen::Vector3d::Constant(1e300);
  RunOptions o;
  o.threads = 2;
  const SweepTable t = table_from(run_sweep(c, o));
  const auto sums = t.summaries();
  ASSERT_EQ(sums.size(), 1u);
  EXPECT_EQ(sums[0].diverged, 2u);
  EXPECT_TRUE(std::isnan(sums[0].position_median_m));
  EXPECT_TRUE(t.runs[0].diverged);
  fs::create_directories(d / "out");
  write_sweep_outputs(t, (d / "out").string());
  const std::string csv = slurp(d / "out" / "sweep.csv");
  EXPECT_NE(csv.find(",2,2\n"), std::string::npos) << csv;  // runs 2, diverged 2
}

// The sweep's rank columns are `quadnav observe --filter full --all`'s max (rank) and min
// (rank_min) rank for every one of the 63 sets along the default flight (no filter runs: the
// analysis alone), and the rank follows the rule of docs/estimation.md: 19 of 63 sets reach 15.
TEST(Sweep, RankEqualsQuadnavObserveForAll63Sets) {
  SweepConfig c = default_sweep_config();
  const std::vector<SetObservability> obs = sweep_observability(c);
  ASSERT_EQ(obs.size(), 63u);
  const auto r = run_quadnav("observe --filter full --all");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  std::size_t compared = 0;
  int full = 0;
  while (std::getline(lines, line)) {
    std::istringstream f(line);
    std::string name;
    int sensors = 0, min_rank = 0, max_rank = 0;
    std::string median, max_cond;
    if (!(f >> name >> sensors >> min_rank >> max_rank >> median >> max_cond)) continue;
    estimation::IrMask m = 0;
    try {
      m = estimation::parse_ir_mask(name);
    } catch (const std::invalid_argument&) {
      continue;
    }
    ASSERT_GE(m, 1);
    const SetObservability& o = obs[m - 1u];
    EXPECT_EQ(o.mask, m);
    EXPECT_EQ(o.rank_min, min_rank) << name;
    EXPECT_EQ(o.rank_max, max_rank) << name;
    // The condition number printed with 3 significant digits.
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", o.condition_median);
    EXPECT_EQ(std::string(buf), median) << name;
    ++compared;
  }
  EXPECT_EQ(compared, 63u) << r.output;
  for (const auto& o : obs) full += o.rank_max == 15 ? 1 : 0;
  EXPECT_EQ(full, 19);
  // The same table as CSV with --out (quiet: nothing printed), the numbers in full.
  const fs::path d = fresh_dir("observe_all_csv");
  const auto q = run_quadnav("observe --filter full --all -q --out " + d.string());
  ASSERT_EQ(q.exit_code, 0) << q.output;
  EXPECT_EQ(q.output, "");
  std::ifstream csv(d / "observability_sets.csv");
  std::getline(csv, line);
  EXPECT_EQ(line, "set,mask,n_sensors,rank_min,rank_max,condition_median,condition_max");
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    std::istringstream f(line);
    std::string name, mask, sensors, rmin, rmax, median;
    ASSERT_TRUE(std::getline(f, name, ',') && std::getline(f, mask, ',') && std::getline(f, sensors, ',') &&
                std::getline(f, rmin, ',') && std::getline(f, rmax, ',') && std::getline(f, median, ','))
        << line;
    const SetObservability& o = obs[rows];
    EXPECT_EQ(estimation::parse_ir_mask(name), o.mask) << line;
    EXPECT_EQ(std::stoi(mask), o.mask) << line;
    EXPECT_EQ(std::stoi(rmin), o.rank_min) << line;
    EXPECT_EQ(std::stoi(rmax), o.rank_max) << line;
    if (std::isfinite(o.condition_median)) {
      EXPECT_NEAR(std::stod(median), o.condition_median, 1e-9 * o.condition_median) << line;
    } else {
      EXPECT_EQ(median, "") << line;  // infinite: an empty cell
    }
    ++rows;
  }
  EXPECT_EQ(rows, 63u);
}

// The command line: shards written by `quadnav sweep --shard`, joined by `quadnav merge`; the
// merge refuses overlapping or missing shards with exit code 2; --quiet prints nothing, before or
// after the subcommand; progress off a terminal is whole lines; --threads 0 and 5000 are refused.
TEST(SweepCli, ShardsMergeToTheSingleRunAndBadMergesExitWith2) {
  const fs::path d = small_setup("cli");
  const std::string cfg = (d / "sweep.yaml").string();
  const auto single = run_quadnav("sweep " + cfg + " --out " + (d / "single").string() + " --threads 2 --no-plot");
  ASSERT_EQ(single.exit_code, 0) << single.output;
  EXPECT_EQ(single.output.find('\r'), std::string::npos);  // no redrawn line when stderr is no terminal
  EXPECT_NE(single.output.find("runs (100 %)"), std::string::npos) << single.output;  // but the last line
  const auto quiet = run_quadnav("-q sweep " + cfg + " --out " + (d / "quiet").string() + " --no-plot");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.output;
  EXPECT_EQ(quiet.output, "");
  const auto quiet_after = run_quadnav("sweep " + cfg + " --out " + (d / "quiet").string() + " --no-plot -q");
  ASSERT_EQ(quiet_after.exit_code, 0) << quiet_after.output;
  EXPECT_EQ(quiet_after.output, "");
  EXPECT_EQ(slurp(d / "quiet" / "sweep.csv"), slurp(d / "single" / "sweep.csv"));
  for (const char* threads : {"0", "5000"}) {
    const auto r = run_quadnav("sweep " + cfg + " --out " + (d / "threads").string() + " --threads " + threads);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  }
  for (const char* s : {"0/2", "1/2"}) {
    const auto r = run_quadnav("-q sweep " + cfg + " --out " + (d / "shards").string() + " --shard " + s);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto m = run_quadnav("merge --no-plot --out " + (d / "merged").string() + " " + (d / "shards").string());
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(slurp(d / "merged" / "sweep.csv"), slurp(d / "single" / "sweep.csv"));
  EXPECT_EQ(slurp(d / "merged" / "runs.csv"), slurp(d / "single" / "runs.csv"));
  const auto m2 = run_quadnav("-q merge --no-plot " + (d / "merged2").string() + " " + (d / "shards").string());
  ASSERT_EQ(m2.exit_code, 0) << m2.output;
  EXPECT_EQ(slurp(d / "merged2" / "sweep.csv"), slurp(d / "single" / "sweep.csv"));

  const std::string s0 = (d / "shards" / "shard-0-of-2.txt").string();
  const std::string s1 = (d / "shards" / "shard-1-of-2.txt").string();
  const auto missing = run_quadnav("merge --out " + (d / "bad").string() + " " + s0);
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("in no shard"), std::string::npos) << missing.output;
  const auto overlap = run_quadnav("merge --out " + (d / "bad").string() + " " + s0 + " " + s1 + " " + s0);
  EXPECT_EQ(overlap.exit_code, 2) << overlap.output;
  EXPECT_NE(overlap.output.find("overlapping"), std::string::npos) << overlap.output;
  EXPECT_FALSE(fs::exists(d / "bad" / "sweep.csv"));
  const auto bad_shard = run_quadnav("sweep " + cfg + " --out " + (d / "x").string() + " --shard 2/2");
  EXPECT_EQ(bad_shard.exit_code, 2) << bad_shard.output;
  const auto bad_cfg = run_quadnav("sweep " + (d / "nowhere.yaml").string() + " --out " + (d / "x").string());
  EXPECT_EQ(bad_cfg.exit_code, 2) << bad_cfg.output;
}

}  // namespace
}  // namespace quadnav::sweep
