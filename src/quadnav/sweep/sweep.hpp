#pragma once
// Monte Carlo sweep over IR sensor sets (issue 6 item 2): every set of the config x N seeded runs
// of one scenario, each run estimated by the full navigation filter with that set.
//
// Work items are (set, run) pairs numbered run-major: item = run * n_sets + set_index. The result
// of an item depends only on (config, run index): the flight of run r is seeded with
// run_seed(base_seed, r) whatever set is estimated on it, so all sets see the same N flights and
// are compared on the same noise (common random numbers), and neither the thread count, the
// scheduling nor the shard changes a single bit. A shard is a contiguous slice of the items (so
// each shard flies only the few flights its slice needs); shards are joined by merge_shards.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/math/statistics.hpp"
#include "quadnav/sweep/sweep_config.hpp"

namespace quadnav::sweep {

/// Seed of run r's flight: splitmix64(splitmix64(base_seed) + r) (sensors::stream_seed), so
/// neighbouring base seeds do not share runs.
std::uint64_t run_seed(std::uint64_t base_seed, std::uint64_t run);

struct Item {
  std::size_t index{0};
  std::size_t set_index{0};
  estimation::IrMask mask{0};
  std::uint64_t run{0};
};
std::size_t item_count(const SweepConfig& config);
Item item_at(const SweepConfig& config, std::size_t index);

/// Shard i of n (0 <= i < n).
struct Shard {
  std::size_t index{0};
  std::size_t count{1};
};
/// Parses "i/n"; throws io::InputError (key "--shard").
Shard parse_shard(const std::string& text);
/// The contiguous slice [first, end) of `total` items that shard i of n runs: floor(i total / n).
struct ItemRange {
  std::size_t first{0};
  std::size_t end{0};
};
ItemRange shard_range(std::size_t total, Shard shard);

/// One filter run: errors are RMS over the scored rows (time >= score_after_s after the filter's
/// initialisation) of the 3-D error norm (position, velocity, both biases) and of the rotation
/// angle of the attitude error (BROAD metric); mean_nees over the same rows (15 states).
struct RunResult {
  std::size_t item{0};
  estimation::IrMask mask{0};
  std::uint64_t run{0};
  std::uint64_t seed{0};
  double position_rmse_m{0.0};
  double velocity_rmse_m_s{0.0};
  double attitude_rmse_rad{0.0};
  double gyro_bias_rmse_rad_s{0.0};
  double acc_bias_rmse_m_s2{0.0};
  double mean_nees{0.0};
  int nees_dof{0};
  // The filter threw or a score is not finite (scores are then NaN), or the run's verdict is
  // invalid (`invalid`; scores kept).
  bool diverged{false};
  bool invalid{false};  // not in runs.csv: a run read back from it has diverged only
};

/// Rank and condition number of W (6-19) of the full filter with a set, at the true states and
/// IMU inputs of the scenario as configured (its own seed), one point every observability_every_s
/// from t = observability_every_s on: exactly the points and numbers of
/// `quadnav observe --filter full --ir SET --every S`. sweep.csv's `rank` is the maximum over the
/// points (the rank the flight reaches; the first seconds on the ground, level with no rates, are
/// rank 14 even with six sensors), `rank_min` the minimum, `condition` the median.
struct SetObservability {
  estimation::IrMask mask{0};
  int rank_min{0};
  int rank_max{0};
  int states{15};
  double condition_median{0.0};
  double condition_max{0.0};
  std::size_t points{0};
};
std::vector<SetObservability> sweep_observability(const SweepConfig& config);

/// What a sweep (or a shard of one) produced: enough to write every output or to merge.
struct SweepMeta {
  std::string config_hash;
  std::string scenario_name;
  std::string scenario_source;
  std::string estimator;  // path or "defaults"
  double duration_s{0.0};
  std::uint64_t runs{0};
  std::uint64_t base_seed{0};
  double score_after_s{0.0};
  double observability_every_s{0.0};
  std::vector<estimation::IrMask> sets;
};
SweepMeta sweep_meta(const SweepConfig& config);

struct ShardResult {
  SweepMeta meta;
  Shard shard{};
  std::size_t total_items{0};
  ItemRange range{};
  std::vector<SetObservability> observability;  // one per set of meta.sets, in that order
  std::vector<RunResult> runs;                  // items range.first .. range.end - 1, in order
};

struct RunOptions {
  unsigned threads{1};  // 0: std::thread::hardware_concurrency()
  Shard shard{};
  // false: skip the rank/condition analysis (benchmarks of the filter runs alone); the
  // observability of the result is then empty and the outputs show zero ranks.
  bool observability{true};
  // Called after each finished item (from the worker threads, serialised by a mutex).
  std::function<void(std::size_t done, std::size_t total)> progress{};
};

/// Runs the items of the shard on `threads` workers (a shared queue; each flight is flown once
/// per process and shared by the workers that estimate on it). A filter failure marks the run
/// diverged; a failing flight or internal error is rethrown.
ShardResult run_sweep(const SweepConfig& config, const RunOptions& options);

/// One run alone (the benchmark's unit): flies run `run` and estimates it with `mask`.
RunResult run_one(const SweepConfig& config, estimation::IrMask mask, std::uint64_t run);

/// Per-set statistics over the runs that did not diverge.
struct SetSummary {
  estimation::IrMask mask{0};
  std::string name;
  int sensors{0};
  SetObservability observability;
  std::uint64_t runs{0}, diverged{0};
  double position_median_m{0}, position_mean_m{0};
  double velocity_median_m_s{0}, velocity_mean_m_s{0};
  double attitude_median_rad{0}, attitude_mean_rad{0};
  double gyro_bias_median_rad_s{0}, gyro_bias_mean_rad_s{0};
  double acc_bias_median_m_s2{0}, acc_bias_mean_m_s2{0};
  double mean_nees{0};
  int nees_dof{0};
  // 95 % interval of the average of (runs - diverged) independent chi-square(dof) values: the
  // band the runs' ANEES lies in at any one time (Bar-Shalom's Monte Carlo test).
  math::Interval nees_bounds{};
};

/// The whole sweep: every item once, in order.
struct SweepTable {
  SweepMeta meta;
  std::vector<SetObservability> observability;
  std::vector<RunResult> runs;
  std::vector<SetSummary> summaries() const;
};

/// A single-process sweep's table (the shard must be 0/1).
SweepTable table_from(ShardResult shard);

/// Joins shards: same config hash and sets, identical observability, every item exactly once.
/// Throws io::InputError naming the shard file (`names[i]` for shard i) otherwise.
SweepTable merge_shards(std::vector<ShardResult> shards, const std::vector<std::string>& names);

/// sweep.csv (one row per set), runs.csv (one row per run), summary.json in dir, atomically.
void write_sweep_outputs(const SweepTable& table, const std::string& dir);

/// A shard file (text, round-trip exact numbers) and back. read_shard throws io::InputError.
void write_shard(const ShardResult& shard, const std::string& path);
ShardResult read_shard(const std::string& path);

}  // namespace quadnav::sweep
