#include "quadnav/io/text.hpp"
#include "quadnav/sweep/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <charconv>
#include <cmath>
#include <exception>
#include <fstream>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadnav/io/error.hpp"
#include "quadnav/io/input_file.hpp"
#include "quadnav/io/output.hpp"
#include "quadnav/sensors/random.hpp"
#include "quadnav/sim/flight_log.hpp"
#include "quadnav/sim/flight_points.hpp"

namespace quadnav::sweep {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

RunResult estimate_item(const SweepConfig& config, const sim::FlightLog& flight, estimation::IrMask mask,
                        std::uint64_t run) {
  RunResult r;
  r.mask = mask;
  r.run = run;
  r.seed = run_seed(config.base_seed, run);
  replay::EstimateConfig cfg = config.estimate;
  cfg.filter = replay::FilterKind::kFull;
  cfg.ir = mask;
  cfg.score_after_s = config.score_after_s;
  try {
    const replay::EstimateRun est = replay::run_estimate(flight.sensors, cfg, &flight.truth);
    const auto& s = est.summary;
    r.position_rmse_m = s.position_rmse_m;
    r.velocity_rmse_m_s = s.velocity_rmse_m_s;
    r.attitude_rmse_rad = s.attitude_total_rmse_rad;
    r.gyro_bias_rmse_rad_s = s.gyro_bias_rmse_rad_s;
    r.acc_bias_rmse_m_s2 = s.acc_bias_rmse_m_s2;
    r.mean_nees = s.mean_nees;
    r.nees_dof = s.nees_dof;
    for (const double v : {r.position_rmse_m, r.velocity_rmse_m_s, r.attitude_rmse_rad, r.gyro_bias_rmse_rad_s,
                           r.acc_bias_rmse_m_s2, r.mean_nees}) {
      if (!std::isfinite(v)) r.diverged = true;
    }
    // A run whose estimate cannot be trusted counts as diverged however its numbers look
    // (docs/reliability.md, "Validity and the verdict"); runs.csv keeps them.
    r.invalid = s.verdict.verdict == estimation::Verdict::kInvalid;
  } catch (const io::InputError&) {
    throw;  // the log cannot initialise the filter: a configuration problem, not a divergence
  } catch (const std::runtime_error&) {
    r.diverged = true;  // the filter's finite checks threw (ekf.hpp)
  }
  if (r.diverged) {
    r.position_rmse_m = r.velocity_rmse_m_s = r.attitude_rmse_rad = kNaN;
    r.gyro_bias_rmse_rad_s = r.acc_bias_rmse_m_s2 = r.mean_nees = kNaN;
  }
  r.diverged = r.diverged || r.invalid;
  return r;
}

sim::Scenario run_scenario(const SweepConfig& config, std::uint64_t run) {
  sim::Scenario s = config.scenario;
  s.seed = run_seed(config.base_seed, run);
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0.0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Numbers in shard files and outputs: shortest text that reads back to the same double.
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  return io::format_double(v);  // "inf" / "-inf" for infinities
}

void add_field(std::string& line, const std::string& field, char sep = ',') {
  if (!line.empty()) line += sep;
  line += field;
}

// CSV cell: NaN is an empty cell (design), infinity "inf".
std::string cell(double v) { return std::isnan(v) ? std::string() : io::format_double(v); }

double parse_num(const std::string& text, const std::string& file, std::size_t line, const std::string& what) {
  if (text == "nan") return kNaN;
  if (text == "inf") return std::numeric_limits<double>::infinity();
  if (text == "-inf") return -std::numeric_limits<double>::infinity();
  double v = 0.0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (res.ec != std::errc() || res.ptr != text.data() + text.size()) {
    throw io::InputError(file, line, what, "not a number: '" + text + "'");
  }
  return v;
}

std::uint64_t parse_u64(const std::string& text, const std::string& file, std::size_t line, const std::string& what) {
  std::uint64_t v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || res.ec != std::errc() || res.ptr != text.data() + text.size()) {
    throw io::InputError(file, line, what, "not a non-negative integer: '" + text + "'");
  }
  return v;
}

using io::split;

bool same_observability(const SetObservability& a, const SetObservability& b) {
  auto eq = [](double x, double y) { return (std::isnan(x) && std::isnan(y)) || x == y; };
  return a.mask == b.mask && a.rank_min == b.rank_min && a.rank_max == b.rank_max && a.states == b.states &&
         eq(a.condition_median, b.condition_median) && eq(a.condition_max, b.condition_max) && a.points == b.points;
}

Item item_of(const std::vector<estimation::IrMask>& sets, std::size_t index) {
  Item it;
  it.index = index;
  it.set_index = index % sets.size();
  it.mask = sets[it.set_index];
  it.run = index / sets.size();
  return it;
}

constexpr const char* kShardMagic = "quadnav-sweep-shard 1";

}  // namespace

std::uint64_t run_seed(std::uint64_t base_seed, std::uint64_t run) { return sensors::stream_seed(base_seed, run); }

std::size_t item_count(const SweepConfig& config) { return config.sets.size() * static_cast<std::size_t>(config.runs); }

Item item_at(const SweepConfig& config, std::size_t index) {
  assert(index < item_count(config));
  return item_of(config.sets, index);
}

Shard parse_shard(const std::string& text) {
  const auto parts = split(text, '/');
  Shard s;
  try {
    if (parts.size() != 2) throw std::invalid_argument("");
    s.index = static_cast<std::size_t>(parse_u64(parts[0], "", 0, "--shard"));
    s.count = static_cast<std::size_t>(parse_u64(parts[1], "", 0, "--shard"));
  } catch (const std::exception&) {
    throw io::InputError("", 0, "--shard", "expected i/n with 0 <= i < n, got '" + text + "'");
  }
  if (s.count == 0 || s.index >= s.count) {
    throw io::InputError("", 0, "--shard", "expected i/n with 0 <= i < n, got '" + text + "'");
  }
  return s;
}

ItemRange shard_range(std::size_t total, Shard shard) {
  assert(shard.count > 0 && shard.index < shard.count);
  // 128-bit-free: total * index fits easily for any realistic sweep (< 2^32 items).
  return {total * shard.index / shard.count, total * (shard.index + 1) / shard.count};
}

std::vector<SetObservability> sweep_observability(const SweepConfig& config) {
  const std::vector<sim::FlightPoint> pts = sim::sample_flight(config.scenario, config.observability_every_s);
  const estimation::FullSetup& setup = config.estimate.full_setup;
  const estimation::IrModelForm form = config.estimate.full_tuning.ir_form;
  std::vector<estimation::NavModel::StateVector> xs;
  std::vector<estimation::NavModel::InputVector> us;
  for (const auto& p : pts) {
    const sim::NavLinearisation l = sim::nav_linearisation(p);
    xs.push_back(l.x);
    us.push_back(l.u);
  }
  std::vector<SetObservability> out;
  for (const auto mask : config.sets) {
    const auto reports = estimation::full_observability_along(setup, xs, us, mask, form);
    SetObservability o;
    o.mask = mask;
    o.points = reports.size();
    o.rank_min = reports.empty() ? 0 : 1000;
    std::vector<double> conds;
    for (const auto& r : reports) {
      o.rank_min = std::min(o.rank_min, r.rank);
      o.rank_max = std::max(o.rank_max, r.rank);
      o.states = r.states;
      conds.push_back(r.condition);
    }
    std::sort(conds.begin(), conds.end());
    // The upper median, as `quadnav observe` prints it.
    o.condition_median = conds.empty() ? kNaN : conds[conds.size() / 2];
    o.condition_max = conds.empty() ? kNaN : conds.back();
    out.push_back(o);
  }
  return out;
}

SweepMeta sweep_meta(const SweepConfig& c) {
  SweepMeta m;
  m.config_hash = c.config_hash;
  m.scenario_name = c.scenario.name;
  m.scenario_source = c.scenario.source;
  m.estimator = c.estimator_path.empty() ? "defaults" : c.estimator_path;
  m.duration_s = c.scenario.duration_s;
  m.runs = c.runs;
  m.base_seed = c.base_seed;
  m.score_after_s = c.score_after_s;
  m.observability_every_s = c.observability_every_s;
  m.sets = c.sets;
  return m;
}

RunResult run_one(const SweepConfig& config, estimation::IrMask mask, std::uint64_t run) {
  const sim::FlightLog flight = sim::fly_in_memory(run_scenario(config, run));
  return estimate_item(config, flight, mask, run);
}

ShardResult run_sweep(const SweepConfig& config, const RunOptions& options) {
  ShardResult out;
  out.meta = sweep_meta(config);
  out.shard = options.shard;
  out.total_items = item_count(config);
  out.range = shard_range(out.total_items, options.shard);
  if (options.observability) out.observability = sweep_observability(config);
  const std::size_t n = out.range.end - out.range.first;
  out.runs.resize(n);

  unsigned threads = options.threads != 0 ? options.threads : std::thread::hardware_concurrency();
  threads = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(n, 1))));

  // Flights shared by the workers: flown once by whichever worker needs a run first, dropped when
  // the last of its items in this shard is done.
  using FlightPtr = std::shared_ptr<const sim::FlightLog>;
  std::mutex mu;
  std::map<std::uint64_t, std::shared_future<FlightPtr>> flights;
  std::map<std::uint64_t, std::size_t> remaining;
  for (std::size_t i = out.range.first; i < out.range.end; ++i) ++remaining[item_at(config, i).run];

  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::size_t done = 0;

  auto worker = [&] {
    while (!failed.load()) {
      const std::size_t k = next.fetch_add(1);
      if (k >= n) return;
      const Item it = item_at(config, out.range.first + k);
      try {
        std::shared_future<FlightPtr> f;
        std::promise<FlightPtr> mine;
        bool fly = false;
        {
          std::lock_guard<std::mutex> lock(mu);
          auto found = flights.find(it.run);
          if (found == flights.end()) {
            f = mine.get_future().share();
            flights.emplace(it.run, f);
            fly = true;
          } else {
            f = found->second;
          }
        }
        if (fly) {
          try {
            mine.set_value(std::make_shared<const sim::FlightLog>(sim::fly_in_memory(run_scenario(config, it.run))));
          } catch (...) {
            mine.set_exception(std::current_exception());
          }
        }
        const FlightPtr flight = f.get();
        RunResult r = estimate_item(config, *flight, it.mask, it.run);
        r.item = it.index;
        out.runs[k] = r;
        std::lock_guard<std::mutex> lock(mu);
        if (--remaining[it.run] == 0) flights.erase(it.run);
        ++done;
        if (options.progress) options.progress(done, n);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        failed.store(true);
        return;
      }
    }
  };
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
  return out;
}

std::vector<SetSummary> SweepTable::summaries() const {
  std::vector<SetSummary> out;
  for (std::size_t si = 0; si < meta.sets.size(); ++si) {
    SetSummary s;
    s.mask = meta.sets[si];
    s.name = estimation::ir_mask_name(s.mask);
    s.sensors = std::popcount(static_cast<unsigned>(s.mask));
    if (si < observability.size()) s.observability = observability[si];
    s.observability.mask = s.mask;
    std::vector<double> pos, vel, att, gb, ab, nees;
    for (const auto& r : runs) {
      if (r.mask != s.mask) continue;
      ++s.runs;
      if (r.diverged) {
        ++s.diverged;
        continue;
      }
      pos.push_back(r.position_rmse_m);
      vel.push_back(r.velocity_rmse_m_s);
      att.push_back(r.attitude_rmse_rad);
      gb.push_back(r.gyro_bias_rmse_rad_s);
      ab.push_back(r.acc_bias_rmse_m_s2);
      nees.push_back(r.mean_nees);
      s.nees_dof = r.nees_dof;
    }
    s.position_median_m = median(pos);
    s.position_mean_m = mean(pos);
    s.velocity_median_m_s = median(vel);
    s.velocity_mean_m_s = mean(vel);
    s.attitude_median_rad = median(att);
    s.attitude_mean_rad = mean(att);
    s.gyro_bias_median_rad_s = median(gb);
    s.gyro_bias_mean_rad_s = mean(gb);
    s.acc_bias_median_m_s2 = median(ab);
    s.acc_bias_mean_m_s2 = mean(ab);
    s.mean_nees = mean(nees);
    if (!nees.empty() && s.nees_dof > 0) {
      s.nees_bounds = math::chi2_average_interval(0.95, s.nees_dof, static_cast<int>(nees.size()));
    } else {
      s.nees_bounds = {kNaN, kNaN};
    }
    out.push_back(s);
  }
  return out;
}

SweepTable table_from(ShardResult shard) {
  assert(shard.range.first == 0 && shard.range.end == shard.total_items);
  SweepTable t;
  t.meta = std::move(shard.meta);
  t.observability = std::move(shard.observability);
  t.runs = std::move(shard.runs);
  return t;
}

SweepTable merge_shards(std::vector<ShardResult> shards, const std::vector<std::string>& names) {
  assert(names.size() == shards.size());
  if (shards.empty()) throw io::InputError("", 0, "SHARD", "no shard files given");
  const ShardResult& first = shards.front();
  for (std::size_t i = 1; i < shards.size(); ++i) {
    const ShardResult& s = shards[i];
    if (s.meta.config_hash != first.meta.config_hash) {
      throw io::InputError(names[i], 0, "config_hash",
                           "comes from another config (" + s.meta.config_hash + ") than " + names[0] + " (" +
                               first.meta.config_hash + ")");
    }
    if (s.meta.sets != first.meta.sets || s.total_items != first.total_items || s.meta.runs != first.meta.runs) {
      throw io::InputError(names[i], 0, "sets", "lists other sets or runs than " + names[0]);
    }
    for (std::size_t k = 0; k < s.observability.size(); ++k) {
      if (!same_observability(s.observability[k], first.observability[k])) {
        throw io::InputError(names[i], 0, "set", "observability differs from " + names[0] + " (another program version?)");
      }
    }
  }
  const std::size_t total = first.total_items;
  std::vector<int> owner(total, -1);
  SweepTable t;
  t.meta = first.meta;
  t.observability = first.observability;
  t.runs.resize(total);
  for (std::size_t i = 0; i < shards.size(); ++i) {
    for (auto& r : shards[i].runs) {
      if (r.item >= total) throw io::InputError(names[i], 0, "run", "item " + std::to_string(r.item) + " out of range");
      if (owner[r.item] >= 0) {
        throw io::InputError(names[i], 0, "run",
                             "item " + std::to_string(r.item) + " is also in " + names[static_cast<std::size_t>(owner[r.item])] +
                                 " (overlapping shards)");
      }
      const Item expect = item_of(first.meta.sets, r.item);
      if (r.mask != expect.mask || r.run != expect.run) {
        throw io::InputError(names[i], 0, "run", "item " + std::to_string(r.item) + " holds another set or run than its number says");
      }
      owner[r.item] = static_cast<int>(i);
      t.runs[r.item] = r;
    }
  }
  std::size_t missing = 0, first_missing = 0;
  for (std::size_t k = 0; k < total; ++k) {
    if (owner[k] < 0 && missing++ == 0) first_missing = k;
  }
  if (missing > 0) {
    throw io::InputError("", 0, "SHARD",
                         std::to_string(missing) + " of " + std::to_string(total) + " items are in no shard (first: item " +
                             std::to_string(first_missing) + ")");
  }
  return t;
}

void write_sweep_outputs(const SweepTable& table, const std::string& dir) {
  const std::vector<SetSummary> sums = table.summaries();
  {
    io::AtomicFile f(dir + "/sweep.csv");
    f.write(
        "set,mask,n_sensors,rank,rank_min,states,condition,condition_max,"
        "position_rmse_median_m,position_rmse_mean_m,velocity_rmse_median_m_s,velocity_rmse_mean_m_s,"
        "attitude_rmse_median_rad,attitude_rmse_mean_rad,gyro_bias_rmse_median_rad_s,gyro_bias_rmse_mean_rad_s,"
        "acc_bias_rmse_median_m_s2,acc_bias_rmse_mean_m_s2,mean_nees,nees_dof,nees_lower_95,nees_upper_95,runs,"
        "diverged_runs\n");
    for (const auto& s : sums) {
      const auto& o = s.observability;
      std::string line;
      add_field(line, s.name);
      for (const long long v : {static_cast<long long>(s.mask), static_cast<long long>(s.sensors),
                                static_cast<long long>(o.rank_max), static_cast<long long>(o.rank_min),
                                static_cast<long long>(o.states)}) {
        add_field(line, std::to_string(v));
      }
      for (const double v : {o.condition_median, o.condition_max, s.position_median_m, s.position_mean_m,
                             s.velocity_median_m_s, s.velocity_mean_m_s, s.attitude_median_rad, s.attitude_mean_rad,
                             s.gyro_bias_median_rad_s, s.gyro_bias_mean_rad_s, s.acc_bias_median_m_s2,
                             s.acc_bias_mean_m_s2, s.mean_nees}) {
        add_field(line, cell(v));
      }
      add_field(line, std::to_string(s.nees_dof));
      add_field(line, cell(s.nees_bounds.lower));
      add_field(line, cell(s.nees_bounds.upper));
      add_field(line, std::to_string(s.runs));
      add_field(line, std::to_string(s.diverged));
      line += '\n';
      f.write(line);
    }
    f.commit();
  }
  {
    io::AtomicFile f(dir + "/runs.csv");
    f.write(
        "set,mask,run,seed,position_rmse_m,velocity_rmse_m_s,attitude_rmse_rad,gyro_bias_rmse_rad_s,"
        "acc_bias_rmse_m_s2,mean_nees,nees_dof,diverged\n");
    for (const auto& r : table.runs) {
      std::string line;
      add_field(line, estimation::ir_mask_name(r.mask));
      add_field(line, std::to_string(r.mask));
      add_field(line, std::to_string(r.run));
      add_field(line, std::to_string(r.seed));
      for (const double v : {r.position_rmse_m, r.velocity_rmse_m_s, r.attitude_rmse_rad, r.gyro_bias_rmse_rad_s,
                             r.acc_bias_rmse_m_s2, r.mean_nees}) {
        add_field(line, cell(v));
      }
      add_field(line, std::to_string(r.nees_dof));
      add_field(line, r.diverged ? "1" : "0");
      line += '\n';
      f.write(line);
    }
    f.commit();
  }
  io::JsonObject j;
  const SweepMeta& m = table.meta;
  j.add("config_hash", m.config_hash);
  io::JsonObject sc;
  sc.add("name", m.scenario_name).add("source", m.scenario_source).add("duration_s", m.duration_s);
  j.add("scenario", sc);
  j.add("estimator", m.estimator);
  j.add("filter", "full");
  j.add("sets", static_cast<unsigned long long>(m.sets.size()));
  j.add("runs_per_set", static_cast<unsigned long long>(m.runs));
  j.add("base_seed", static_cast<unsigned long long>(m.base_seed));
  j.add("seed_rule", "flight of run r seeded splitmix64(splitmix64(base_seed) + r), the same for every set");
  j.add("score_after_s", m.score_after_s);
  j.add("observability",
        "rank = maximum (rank_min = minimum), condition = median over points every " + io::format_double(m.observability_every_s) +
            " s of the scenario flown with its own seed (quadnav observe --filter full --ir SET)");
  std::uint64_t diverged = 0;
  for (const auto& r : table.runs) diverged += r.diverged ? 1 : 0;
  j.add("filter_runs", static_cast<unsigned long long>(table.runs.size()));
  j.add("diverged_runs", static_cast<unsigned long long>(diverged));
  // The five sets of lowest median position RMSE (runs that did not diverge).
  std::vector<const SetSummary*> ranked;
  for (const auto& s : sums) {
    if (!std::isnan(s.position_median_m)) ranked.push_back(&s);
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const SetSummary* a, const SetSummary* b) { return a->position_median_m < b->position_median_m; });
  io::JsonObject best;
  for (std::size_t i = 0; i < ranked.size() && i < 5; ++i) best.add(ranked[i]->name, ranked[i]->position_median_m);
  j.add("lowest_median_position_rmse_m", best);
  int full_rank = 0;
  for (const auto& s : sums) full_rank += s.observability.rank_max == s.observability.states ? 1 : 0;
  j.add("full_rank_sets", full_rank);
  io::write_text_file(dir + "/summary.json", j.str() + "\n");
}

void write_shard(const ShardResult& s, const std::string& path) {
  std::string text = std::string(kShardMagic) + "\n";
  const SweepMeta& m = s.meta;
  text += "config_hash\t" + m.config_hash + "\n";
  text += "scenario_name\t" + m.scenario_name + "\n";
  text += "scenario_source\t" + m.scenario_source + "\n";
  text += "estimator\t" + m.estimator + "\n";
  text += "duration_s\t" + num(m.duration_s) + "\n";
  text += "runs\t" + std::to_string(m.runs) + "\n";
  text += "base_seed\t" + std::to_string(m.base_seed) + "\n";
  text += "score_after_s\t" + num(m.score_after_s) + "\n";
  text += "observability_every_s\t" + num(m.observability_every_s) + "\n";
  text += "shard\t" + std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count) + "\n";
  text += "items\t" + std::to_string(s.total_items) + "\t" + std::to_string(s.range.first) + "\t" +
          std::to_string(s.range.end) + "\n";
  for (const auto& o : s.observability) {
    text += "set\t" + std::to_string(o.mask) + "\t" + std::to_string(o.rank_min) + "\t" + std::to_string(o.rank_max) +
            "\t" + std::to_string(o.states) + "\t" + num(o.condition_median) + "\t" + num(o.condition_max) + "\t" +
            std::to_string(o.points) + "\n";
  }
  for (const auto& r : s.runs) {
    text += "run\t" + std::to_string(r.item) + "\t" + std::to_string(r.mask) + "\t" + std::to_string(r.run) + "\t" +
            std::to_string(r.seed) + "\t" + num(r.position_rmse_m) + "\t" + num(r.velocity_rmse_m_s) + "\t" +
            num(r.attitude_rmse_rad) + "\t" + num(r.gyro_bias_rmse_rad_s) + "\t" + num(r.acc_bias_rmse_m_s2) + "\t" +
            num(r.mean_nees) + "\t" + std::to_string(r.nees_dof) + "\t" + (r.diverged ? "1" : "0") + "\n";
  }
  text += "end\n";  // a truncated file lacks it
  io::write_text_file(path, text);
}

ShardResult read_shard(const std::string& path) {
  // A shard line holds one run (a few hundred bytes); 1 MiB is room for any set list.
  constexpr io::InputLimits kShardLimits{"sweep shard file", 1024 * io::kMiB, io::kMiB, true};
  std::istringstream in(io::read_input_file(path, kShardLimits));
  ShardResult s;
  std::string line;
  std::size_t ln = 0;
  bool ended = false;
  std::size_t n_sets_expected = 0;
  auto need = [&](const std::vector<std::string>& f, std::size_t n) {
    if (f.size() != n) throw io::InputError(path, ln, f[0], "expected " + std::to_string(n - 1) + " fields");
  };
  while (std::getline(in, line)) {
    ++ln;
    if (ln == 1) {
      if (line != kShardMagic) throw io::InputError(path, 1, "", "not a quadnav sweep shard file");
      continue;
    }
    if (ended) throw io::InputError(path, ln, "end", "text after the end marker");
    const auto f = split(line, '\t');
    const std::string& k = f[0];
    if (k == "end") {
      ended = true;
    } else if (k == "config_hash") {
      need(f, 2);
      s.meta.config_hash = f[1];
    } else if (k == "scenario_name") {
      need(f, 2);
      s.meta.scenario_name = f[1];
    } else if (k == "scenario_source") {
      need(f, 2);
      s.meta.scenario_source = f[1];
    } else if (k == "estimator") {
      need(f, 2);
      s.meta.estimator = f[1];
    } else if (k == "duration_s") {
      need(f, 2);
      s.meta.duration_s = parse_num(f[1], path, ln, k);
    } else if (k == "runs") {
      need(f, 2);
      s.meta.runs = parse_u64(f[1], path, ln, k);
    } else if (k == "base_seed") {
      need(f, 2);
      s.meta.base_seed = parse_u64(f[1], path, ln, k);
    } else if (k == "score_after_s") {
      need(f, 2);
      s.meta.score_after_s = parse_num(f[1], path, ln, k);
    } else if (k == "observability_every_s") {
      need(f, 2);
      s.meta.observability_every_s = parse_num(f[1], path, ln, k);
    } else if (k == "shard") {
      need(f, 2);
      const auto p = split(f[1], '/');
      if (p.size() != 2) throw io::InputError(path, ln, k, "expected i/n");
      s.shard.index = static_cast<std::size_t>(parse_u64(p[0], path, ln, k));
      s.shard.count = static_cast<std::size_t>(parse_u64(p[1], path, ln, k));
    } else if (k == "items") {
      need(f, 4);
      s.total_items = static_cast<std::size_t>(parse_u64(f[1], path, ln, k));
      s.range.first = static_cast<std::size_t>(parse_u64(f[2], path, ln, k));
      s.range.end = static_cast<std::size_t>(parse_u64(f[3], path, ln, k));
    } else if (k == "set") {
      need(f, 8);
      SetObservability o;
      const std::uint64_t mask = parse_u64(f[1], path, ln, k);
      if (mask == 0 || mask > estimation::kAllIr) throw io::InputError(path, ln, k, "bad mask " + f[1]);
      o.mask = static_cast<estimation::IrMask>(mask);
      o.rank_min = static_cast<int>(parse_u64(f[2], path, ln, k));
      o.rank_max = static_cast<int>(parse_u64(f[3], path, ln, k));
      o.states = static_cast<int>(parse_u64(f[4], path, ln, k));
      o.condition_median = parse_num(f[5], path, ln, k);
      o.condition_max = parse_num(f[6], path, ln, k);
      o.points = static_cast<std::size_t>(parse_u64(f[7], path, ln, k));
      s.observability.push_back(o);
      s.meta.sets.push_back(o.mask);
      ++n_sets_expected;
    } else if (k == "run") {
      need(f, 13);
      RunResult r;
      r.item = static_cast<std::size_t>(parse_u64(f[1], path, ln, k));
      const std::uint64_t mask = parse_u64(f[2], path, ln, k);
      if (mask == 0 || mask > estimation::kAllIr) throw io::InputError(path, ln, k, "bad mask " + f[2]);
      r.mask = static_cast<estimation::IrMask>(mask);
      r.run = parse_u64(f[3], path, ln, k);
      r.seed = parse_u64(f[4], path, ln, k);
      r.position_rmse_m = parse_num(f[5], path, ln, k);
      r.velocity_rmse_m_s = parse_num(f[6], path, ln, k);
      r.attitude_rmse_rad = parse_num(f[7], path, ln, k);
      r.gyro_bias_rmse_rad_s = parse_num(f[8], path, ln, k);
      r.acc_bias_rmse_m_s2 = parse_num(f[9], path, ln, k);
      r.mean_nees = parse_num(f[10], path, ln, k);
      r.nees_dof = static_cast<int>(parse_u64(f[11], path, ln, k));
      if (f[12] != "0" && f[12] != "1") throw io::InputError(path, ln, k, "diverged must be 0 or 1");
      r.diverged = f[12] == "1";
      s.runs.push_back(r);
    } else {
      throw io::InputError(path, ln, k, "unknown record");
    }
  }
  if (!ended) throw io::InputError(path, ln, "end", "the shard file is truncated (no end marker)");
  if (s.meta.config_hash.empty() || n_sets_expected == 0) throw io::InputError(path, 0, "config_hash", "header incomplete");
  if (s.total_items != s.meta.sets.size() * s.meta.runs || s.range.first > s.range.end || s.range.end > s.total_items ||
      s.runs.size() != s.range.end - s.range.first) {
    throw io::InputError(path, 0, "items", "the item counts do not match the sets, runs and run records");
  }
  return s;
}

}  // namespace quadnav::sweep
